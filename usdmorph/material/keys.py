"""The morph's texture set, named before anything is written: the fallback's pre-blended keys
(when each is shown), the file of every key of the colour and of every other textured input,
the UDIM tiles, the channel layout and whether the opacity is the colour's alpha.

File names (see docs/conventions.md): ``source_warped.exr`` and ``target_warped.exr`` are the
first and last colour keys, ``blend_NN.exr`` the keys between them, ``<input>_NN.exr`` every
key of another input; with UDIM tiles each name holds ``<UDIM>`` and stands for one file a tile.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..udim import TILE_TOKEN, tile_files


def fallback_key_times(start: float, end: float, count: int) -> list[tuple[float, float]]:
    """(time, weight) of ``count`` pre-blended keys.

    Asset-valued samples are held, not interpolated: key k (weight k/(K-1)) is placed where
    the true weight is halfway between it and key k-1, so every frame shows the key nearest
    its true weight; key 0 sits at START and the last key is shown from halfway on to END.
    """
    if count < 2:
        raise ValueError("fallback keys need at least 2 keys")
    out = [(float(start), 0.0)]
    for k in range(1, count):
        w = k / (count - 1)
        out.append((start + (w - 0.5 / (count - 1)) * (end - start), w))
    return out


@dataclass(frozen=True)
class TextureSet:
    """What the morph's textures are, by name (``folder`` is set once the set is sealed)."""

    keys: tuple[tuple[float, float], ...]  # (time, weight) of each fallback key
    colour: dict  # "source" / "target" -> the warped colour texture's name
    key_names: tuple[str, ...]  # the colour's file per key: source, blend_01 ..., target
    inputs: dict  # each textured input's name -> its file per key
    used: tuple[int, ...]  # the UDIM tiles written; () for one atlas
    layout: str  # Y, YA, RGB or RGBA: the colour EXRs' channels
    opacity: bool  # the surface's opacity is the colour's alpha
    folder: str = ""  # './<stem>_textures/<set>', relative to the output layer

    def names(self) -> list[str]:
        """Every texture's name (with ``<UDIM>`` for a tiled set), in the order written."""
        out = [*self.colour.values(), *self.key_names[1:-1]]
        return out + [n for files in self.inputs.values() for n in files]

    def files(self) -> list[str]:
        """Every file on disk: one a name, or one per tile of a ``<UDIM>`` name."""
        return [f for n in self.names() for f in tile_files(n, self.used)]

    def asset(self, name: str) -> str:
        """A texture's asset path in the stage."""
        return f"{self.folder}/{name}"


def texture_set(start: float, end: float, fallback_keys: int, textured_inputs, used: tuple[int, ...],
                layout: str, opacity: bool) -> TextureSet:
    """Name the morph's textures: ``textured_inputs`` are the other inputs with a texture at
    either end (each gets a file per key, a constant end written as an image for the fallback)."""
    keys = tuple(fallback_key_times(start, end, fallback_keys))
    ext = f".{TILE_TOKEN}.exr" if used else ".exr"  # a UDIM set: one file per tile
    colour = {"source": f"source_warped{ext}", "target": f"target_warped{ext}"}
    # the first and last keys are the warped textures themselves: only the inner ones are blended
    key_names = (colour["source"], *(f"blend_{k:02d}{ext}" for k in range(1, len(keys) - 1)), colour["target"])
    inputs = {name: tuple(f"{name}_{k:02d}{ext}" for k in range(len(keys))) for name in textured_inputs}
    return TextureSet(keys=keys, colour=colour, key_names=key_names, inputs=inputs, used=tuple(used),
                      layout=layout, opacity=opacity)
