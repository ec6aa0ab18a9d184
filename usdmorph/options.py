"""Every option of every verb, declared once.

An option is a field of one of the frozen groups below, with its default, type (the
annotation), help, CLI form, choices, range, whether it shapes the result (and so the job
digest) and whether a batch row may set it. Everything else is rendered from these fields:

- the verbs' argparse parsers (``morph_parser``, ``batch_parser``, ``preview_parser``);
- the keyword arguments ``usdmorph.morph()`` takes (``MorphOptions.from_flat``);
- the batch manifest's keys and its row check (``row_arguments``, ``farm/manifest.py``);
- the job digest (``MorphOptions.digest_fields``) and the report's ``options`` section.

The option's name is the field name: the ``morph()`` keyword and the manifest key; its long
flag is the name with dashes (``uv_blend`` -> ``--uv-blend``). Range checks and the checks
across fields live here once, so the CLI, a script and a manifest row are refused alike, with
one message, before anything runs.

This module is pure stdlib: it is imported by every verb before the heavy libraries load.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from ._version import __version__
from .errors import UsageError
from .runtime.isolate import DEFAULT_TIMEOUT_S

#: the largest warped texture side (and UDIM tile side) usdmorph writes
MAX_TEXTURE_SIZE = 16384
#: the shared-map methods (``uv/shared_map.py`` builds them; a test keeps the two in step)
UV_METHODS = ("arap", "rotate")
#: the texture filters (``warp/resample.py``), in the order the CLI lists them
FILTERS = ("bicubic", "lanczos3", "bilinear", "nearest")
#: EXR compressions (``write/image_write.py``)
EXR_COMPRESSIONS = ("zip", "zips", "piz", "dwaa", "dwab", "zstd", "rle", "none")
#: working colour spaces of the warped EXRs (``read/image_read.py`` converts into them)
WORKING_SPACES = ("lin_rec709", "acescg", "lin_displayp3")
COLORSPACES = ("auto", "sRGB", "raw")
#: the points' path over time (``shape/path.py``)
INTERPOLATIONS = ("linear", "arap")
#: how source vertices find their places on the target (``correspond/match.py``)
CORRESPONDENCES = ("auto", "index", "surface")
#: how the path is written (``write/usd_write.py``)
ENCODINGS = ("points", "blendshape")
LOG_LEVELS = ("debug", "info", "warning", "error")


# --- how an option is declared ---------------------------------------------------------------

@dataclass(frozen=True)
class Spec:
    """What the table knows of one option besides its name, type and default.

    ``cli``: "value" (``--name VALUE``), "flag" (``--name``, store true), "switch" (several
    flags each storing a constant: ``switches``), "positional", or None (Python only).
    ``check``: True when a (non-None) value is allowed; ``problem`` is the message otherwise,
    formatted with ``flag`` and ``value``. ``parse``: turns a value from the CLI or a manifest
    (or a script) into the field's value, raising ``UsageError`` with the user's text.
    """

    help: str = ""
    cli: str | None = "value"
    flags: tuple[str, ...] = ()  # extra spellings before the long one ("-o", "-q")
    metavar: str | None = None
    choices: tuple[str, ...] | None = None
    check: Callable[[Any], bool] | None = None
    problem: str = ""
    parse: Callable[[Any, str], Any] | None = None
    cli_default: Any = None  # what argparse hands over when the flag is absent (frames: "1:48")
    switches: tuple[tuple[str, Any, str], ...] = ()  # (flag, value, help) for cli="switch"
    digest: bool = False  # shapes the result: hashed into the job digest
    #: hashed only when this holds of the run's options (an option that cannot change this
    #: result is left out, so adding one does not make every earlier output look stale)
    digest_if: Callable[[Any], bool] | None = None
    per_row: bool = True  # a batch manifest row may set it
    path: bool = False  # a path: a manifest makes it absolute against its folder
    required: bool = False
    repeat: bool = False  # the flag may be given again and again (argparse's append)


def option(default: Any = None, **spec) -> Any:
    """A dataclass field that is an option (see ``Spec``)."""
    return field(default=default, metadata={"option": Spec(**spec)})


@dataclass(frozen=True)
class Option:
    """One row of the table: the field's name, group, type and default with its ``Spec``."""

    name: str
    group: str
    type: str  # "bool", "int", "float", "str", "frames", "times", ...
    default: Any
    spec: Spec

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")

    def problem(self, value) -> str | None:
        """The message when ``value`` is out of range or not a choice, else None."""
        s = self.spec
        if value is None:
            return None
        if s.choices is not None and value not in s.choices:
            return f"{self.flag} {value!r} is unknown; choose from {', '.join(s.choices)}."
        if s.check is not None and not s.check(value):
            return s.problem.format(flag=self.flag, value=value)
        return None

    def coerce(self, value):
        """A value from a script, the CLI or a manifest as the field's type (UsageError if it
        is not one)."""
        if self.spec.parse is not None and value is not None:
            return self.spec.parse(value, self.flag)
        if value is None:
            return self.default if self.spec.repeat else None  # a repeatable flag not given: none of it
        try:
            if self.type == "bool":
                return bool(value)
            if self.type == "int":
                if isinstance(value, float) and not value.is_integer():
                    raise ValueError
                return int(value)
            if self.type == "float":
                return float(value)
        except (TypeError, ValueError):
            raise UsageError(f"{self.flag} {value!r} is not a {'whole number' if self.type == 'int' else 'number'}.") from None
        return value


def _table(cls) -> tuple[Option, ...]:
    group = getattr(cls, "GROUP", cls.__name__)
    out = []
    for f in dataclasses.fields(cls):
        spec = f.metadata.get("option")
        if spec is None:
            continue
        kind = str(f.type).split("|")[0].strip()
        out.append(Option(name=f.name, group=group, type=kind, default=f.default, spec=spec))
    return tuple(out)


def _positive(v) -> bool:
    return v > 0 and math.isfinite(v)


def parse_frames(value, flag: str = "--frames") -> tuple[float, float]:
    """'START:END' or (start, end) -> (start, end) with START < END."""
    if isinstance(value, str):
        try:
            a, b = value.split(":")
            start, end = float(a), float(b)
        except ValueError:
            raise UsageError(f"{flag} {value!r} is not START:END; write it like 1:48.") from None
        if not (math.isfinite(start) and math.isfinite(end)) or end <= start:
            raise UsageError(f"{flag} {value!r} must have START < END; write it like 1:48.")
        return start, end
    try:
        start, end = (float(v) for v in value)
    except (TypeError, ValueError):
        raise UsageError(f"{flag} {value!r} is not (START, END); write it like (1, 48) or '1:48'.") from None
    if not end > start:
        raise UsageError(f"{flag} {start:g}:{end:g} must have START < END.")
    return start, end


def parse_times(value, flag: str = "--times") -> tuple[float, ...]:
    """'0,0.5,1' or a sequence -> fractions of the frame range, each in [0, 1]."""
    text = value if isinstance(value, str) else ",".join(map(str, value))
    try:
        times = tuple(float(t) for t in text.split(",") if t.strip())
    except ValueError:
        raise UsageError(f"{flag} {text!r} is not a list of numbers; write it like 0,0.5,1.") from None
    if not times or any(not 0.0 <= t <= 1.0 for t in times):
        raise UsageError(f"{flag} {text!r} must list fractions in [0, 1].")
    return times


def parse_variants(value, flag: str = "--variant") -> tuple[tuple[str, str], ...]:
    """Variant selections as ((set, name), ...), in the order given: from 'SET=NAME', several
    of them separated by commas, a list of such strings (a repeated flag, a manifest's list)
    or a mapping {set: name}. A set named twice keeps its last name."""
    if isinstance(value, Mapping):
        items = [f"{k}={v}" for k, v in value.items()]
    elif isinstance(value, str):
        items = [value]
    elif isinstance(value, (list, tuple)):
        items = [v if isinstance(v, str) else "=".join(map(str, v)) for v in value]
    else:
        raise UsageError(f"{flag} {value!r} is not SET=NAME; write it like {flag} modelVariant=Fancy.")
    out: dict[str, str] = {}
    for item in items:
        for part in (p.strip() for p in item.split(",")):
            if not part:
                continue
            name, sep, choice = (t.strip() for t in part.partition("="))
            if not sep or not name or not choice:
                raise UsageError(f"{flag} {part!r} is not SET=NAME; write it like {flag} modelVariant=Fancy.")
            out.pop(name, None)
            out[name] = choice
    return tuple(out.items())


def variants_for(o, role: str) -> tuple[tuple[str, str], ...]:
    """The selections one side reads under: ``--variant`` for both, then the side's own
    (``--source-variant`` / ``--target-variant``), which win for a set both name."""
    both = dict(o.variant)
    both.update(dict(o.source_variant if role == "source" else o.target_variant))
    return tuple(both.items())


# --- morph: five groups --------------------------------------------------------------------------

@dataclass(frozen=True)
class ReadOptions:
    """Which meshes, UVs and textures are read, and how the textures are decoded."""

    GROUP = "reading"
    source_prim: str | None = option(None, metavar="PATH", digest=True,
                                     help="what to morph of the source: a Mesh, or any prim (every mesh below it a "
                                     "render shows); default: every such mesh under the defaultPrim, else in the stage")
    target_prim: str | None = option(None, metavar="PATH", digest=True,
                                     help="what to morph onto of the target (as --source-prim)")
    time: float | None = option(None, digest=True,
                                help="time code to read points at (default: the default value, else the first sample)")
    uv_primvar: str = option("st", metavar="NAME", digest=True, help="UV primvar name (default: st)")
    # the overrides' content is hashed with the other files read, not their paths
    source_texture: str | None = option(None, metavar="FILE", path=True,
                                        help="source colour texture (default: from the bound material)")
    target_texture: str | None = option(None, metavar="FILE", path=True, help="target colour texture")
    source_colorspace: str | None = option(None, choices=COLORSPACES, digest=True,
                                           help="decode the source texture as this (default: auto)")
    target_colorspace: str | None = option(None, choices=COLORSPACES, digest=True,
                                           help="decode the target texture as this")
    # hashed only when set, so that outputs made before variants could be chosen stay current
    variant: tuple = option((), metavar="SET=NAME", digest=True, repeat=True, parse=parse_variants,
                            digest_if=lambda o: bool(o.read.variant),
                            help="select variant NAME of variant set SET on both inputs (repeatable; the set is looked "
                            "for on the default prim, then below it; default: the layer's own selections)")
    source_variant: tuple = option((), metavar="SET=NAME", digest=True, repeat=True, parse=parse_variants,
                                   digest_if=lambda o: bool(o.read.source_variant),
                                   help="select a variant on the source only (repeatable; wins over --variant)")
    target_variant: tuple = option((), metavar="SET=NAME", digest=True, repeat=True, parse=parse_variants,
                                   digest_if=lambda o: bool(o.read.target_variant),
                                   help="select a variant on the target only (repeatable; wins over --variant)")


@dataclass(frozen=True)
class CorrespondenceOptions:
    """Where each source vertex goes on the target: vertex k to vertex k, or a surface fit."""

    GROUP = "correspondence"
    correspondence: str = option("auto", choices=CORRESPONDENCES, digest=True,
                                 digest_if=lambda o: o.match.correspondence != "auto",
                                 help="index: vertex k goes to vertex k (one topology); surface: the source aligned, "
                                 "bent onto the target and projected, for any two meshes; auto: index when both have "
                                 "one topology and no --landmarks are given, else surface (default: auto)")
    # its content is hashed with the other files read
    landmarks: str | None = option(None, metavar="FILE.json", path=True,
                                   help='pairs of points that must land on each other: {"landmarks": [{"name": "eye", '
                                   '"source": [x, y, z] or {"vertex": N}, "target": ...}]}, positions in each stage\'s '
                                   "world space; needed where the shapes differ (see the README)")
    regions: str = option("auto", metavar="auto|off|FILE.json", digest=True,
                          digest_if=lambda o: o.match.regions != "auto",
                          help="parts as regions: where both meshes have GeomSubsets of matching names (case-"
                          "insensitive: Body/body), each part goes onto its namesake; off: none; FILE.json pairs names "
                          'that differ: {"regions": {"Body": "body"}} (default: auto)')
    end_tolerance: float = option(0.002, metavar="F", digest=True, check=lambda v: 0.0 < v <= 0.1,
                                  digest_if=lambda o: o.match.end_tolerance != 0.002,
                                  problem="{flag} {value} must lie in (0, 0.1] (a share of the target's diagonal).",
                                  help="how close the last frame must come to the target, as a share of its diagonal: "
                                  "the end surface is pulled over the target until 99%% of the target's area lies this "
                                  "close to it, and the log warns where it does not (default 0.002)")
    # whether a poor fit is written changes no byte of what is written: not hashed
    accept_poor_match: bool = option(False, cli="flag",
                                     help="write the morph even where the surface fit leaves more than 10%% of the "
                                     "target's area farther than 2%% of its diagonal from the source (refused by "
                                     "default, exit 65); the log warns with the figures")


@dataclass(frozen=True)
class SharedUVOptions:
    """The shared UV map: its method, where it sits between the two maps, its layout."""

    GROUP = "shared UV map"
    uv_method: str = option("arap", choices=UV_METHODS, digest=True,
                            help="arap: charts from both maps' seams, as-rigid-as-possible interpolation, no more folds "
                            "than the better input map, packed; rotate: the thesis's one global rotation and linear "
                            "blend (default: arap)")
    uv_blend: float = option(0.5, metavar="T", digest=True, check=lambda v: 0.0 <= v <= 1.0,
                             problem="{flag} {value} must lie in [0, 1].",
                             help="0 = like the source map, 1 = like the target map (default 0.5)")
    texture_size: int | None = option(None, metavar="N", digest=True, check=lambda v: 1 <= v <= MAX_TEXTURE_SIZE,
                                      problem="{flag} {value} must lie in [1, %d]." % MAX_TEXTURE_SIZE,
                                      help="warped texture size NxN (default: the larger input)")
    padding: int | None = option(None, metavar="TEXELS", digest=True, check=lambda v: 0 <= v <= 1024,
                                 problem="{flag} {value} must lie in [0, 1024] texels.",
                                 help="gap between charts in the warped textures (default: max(4, size/256)); the two "
                                 "sides of a seam agree at MIP level k when it is at least 3 x 2^k")
    udim_out: bool = option(False, cli="flag", digest=True,
                            help="write UDIM tiles (<stem>.1001.exr ...) instead of one atlas: charts packed whole into "
                            "as many tiles as the inputs have, each the inputs' tile size (--texture-size sets it); "
                            "needs --uv-method arap")
    udim_tiles: int | None = option(None, metavar="N", digest=True, check=lambda v: 1 <= v <= 100,
                                    problem="{flag} {value} must lie in [1, 100] (tiles 1001-1100).",
                                    help="with --udim-out: pack into at most N tiles (1-100)")


@dataclass(frozen=True)
class TextureOptions:
    """How the textures are looked up through the map and written."""

    GROUP = "textures"
    filter: str = option("bicubic", choices=FILTERS, digest=True,
                         help="texture lookup: bicubic (Catmull-Rom, default), lanczos3, bilinear, or nearest (the "
                         "thesis's copy); all but nearest are supersampled where the shared map shrinks the texture")
    half: bool | None = option(None, cli="switch", digest=True, switches=(
        ("--float", False, "write 32-bit float EXRs (default: half, or float when an input is 16-bit or 32-bit float)"),
        ("--half", True, "write half-float EXRs whatever the inputs")))
    compression: str = option("zip", choices=EXR_COMPRESSIONS, digest=True,
                              help="EXR compression (default: zip, lossless; dwaa/dwab are lossy)")
    working_space: str = option("lin_rec709", choices=WORKING_SPACES, digest=True,
                                help="colour space of the warped EXRs, recorded in the stage (default: lin_rec709)")
    tiled: bool = option(False, cli="flag", digest=True,
                         help="write tiled (64x64), MIP-mapped EXRs, what farm renderers read fastest")


@dataclass(frozen=True)
class AnimationOptions:
    """The frame range and the material's time-varying mix."""

    GROUP = "animation and shading"
    frames: tuple = option((1.0, 48.0), metavar="START:END", digest=True, parse=parse_frames, cli_default="1:48",
                           help="frame range of the morph (default 1:48)")
    fps: float = option(24.0, digest=True, check=_positive, problem="{flag} {value} must be positive.",
                        help="frames per second (default 24)")
    fallback_keys: int = option(5, metavar="K", digest=True, check=lambda v: v >= 2,
                                problem="{flag} {value} must be at least 2.",
                                help="pre-blended keys for the UsdPreviewSurface fallback (default 5)")
    material_interface: bool = option(False, cli="flag", digest=True,
                                      help="put the time-sampled mix weight on a Material input")
    interpolation: str = option("linear", choices=INTERPOLATIONS, digest=True,
                                digest_if=lambda o: o.animation.interpolation != "linear",
                                help="the points' path: linear (two samples, as every DCC's blend shapes; what "
                                "turns shrinks on the way) or arap (each face's rotation and stretch interpolated, "
                                "a sample a frame; rigid turns stay rigid) (default: linear)")
    encoding: str = option("points", choices=ENCODINGS, digest=True,
                           digest_if=lambda o: o.animation.encoding != "points",
                           help="points: time-sampled points (default); blendshape: the mesh under a SkelRoot with "
                           "UsdSkel blend shapes (one for a linear path; one per kept sample, hat-shaped weights, "
                           "for arap), what DCCs and game engines read as morph targets")
    path_tolerance: float = option(1e-4, metavar="F", digest=True, check=lambda v: 0.0 <= v <= 0.1,
                                   digest_if=lambda o: o.animation.interpolation != "linear",
                                   problem="{flag} {value} must lie in [0, 0.1] (a share of the bounding-box diagonal).",
                                   help="with --interpolation arap: drop a frame's sample where USD's linear "
                                   "interpolation between the kept ones stays within F of the diagonal (default "
                                   "1e-4; 0 keeps every frame)")


@dataclass(frozen=True)
class RunOptions:
    """How the run behaves: replacing, locks, budgets, threads, what else it writes. None of
    these changes the result, so none is in the job digest."""

    GROUP = "run"
    force: bool = option(False, cli="flag", help="replace an existing output")
    skip_unchanged: bool = option(False, cli="flag", per_row=False,
                                  help="when OUTPUT was made by usdmorph: do nothing if its inputs and options are "
                                  "unchanged (the digest of the files' content, the options and the version it "
                                  "records), make it again if they changed")
    wait_lock: float = option(0.0, metavar="S", check=lambda v: v >= 0, problem="{flag} {value} must be 0 or more seconds.",
                              help="wait up to S seconds for another run writing the same output (default: fail at "
                              "once, exit 75)")
    report: str | None = option(None, metavar="FILE.json", path=True,
                                help="write what was read, the shared map's quality (charts, folds, overlap, "
                                "distortion, density), sizes and timings")
    debug_images: str | None = option(None, metavar="DIR", path=True,
                                      help="write PNG pictures of the UV maps and warped textures")
    read_timeout: float | None = option(None, metavar="S", check=_positive,
                                        problem="{flag} {value} must be a positive number of seconds.",
                                        help="seconds the child process that reads the USD inputs may take (default: "
                                        "10 + 2 per MiB of the two layers and the USD files beside them, which they may reference, at most %g)" % DEFAULT_TIMEOUT_S)
    read_memory_mb: int | None = option(None, metavar="MB", check=lambda v: v >= 256,
                                        problem="{flag} {value} is too small; the USD library alone needs about "
                                        "1,200 MiB.",
                                        help="address-space cap of that child process (default: 2048 + 24 per MiB of "
                                        "the same files, at most half the machine's memory, 2-16 GiB)")
    threads: int = option(0, check=lambda v: v >= 0, problem="{flag} {value} must be 0 (all cores) or more.",
                          help="cap the threads of OpenImageIO, OpenEXR and the compiled kernels (default: all cores)")
    isolate: bool = option(True, cli=None, per_row=False,
                           help="read and verify in child processes (False: in this process, for tests and debuggers)")


GROUPS = {"read": ReadOptions, "match": CorrespondenceOptions, "shared_uv": SharedUVOptions, "textures": TextureOptions,
          "animation": AnimationOptions, "run": RunOptions}
MORPH_OPTIONS: tuple[Option, ...] = tuple(o for cls in GROUPS.values() for o in _table(cls))
_BY_NAME = {o.name: o for o in MORPH_OPTIONS}
_GROUP_OF = {o.name: key for key, cls in GROUPS.items() for o in _table(cls)}


def _udim_tiles_need_udim_out(o: MorphOptions) -> str | None:
    if o.shared_uv.udim_tiles is not None and not o.shared_uv.udim_out:
        return "--udim-tiles needs --udim-out."
    return None


def _udim_out_needs_arap(o: MorphOptions) -> str | None:
    if o.shared_uv.udim_out and o.shared_uv.uv_method != "arap":
        return ("--udim-out lays charts out over UDIM tiles, which only --uv-method arap does; "
                "drop --uv-method rotate or --udim-out.")
    return None


def _index_takes_no_landmarks(o: MorphOptions) -> str | None:
    if o.match.correspondence == "index" and o.match.landmarks:
        return ("--correspondence index pairs vertex k with vertex k; --landmarks needs --correspondence surface "
                "(or auto).")
    return None


#: the order in which a morph's options are checked (the first problem is the one reported):
#: single options by name, checks across options as functions
MORPH_CHECKS = ("uv_blend", "uv_method", "filter", "working_space", "compression", "fps", "fallback_keys", "padding",
                "udim_tiles", _udim_tiles_need_udim_out, _udim_out_needs_arap, "texture_size", "read_timeout",
                "read_memory_mb", "wait_lock", "threads", "source_colorspace", "target_colorspace", "interpolation",
                "encoding", "path_tolerance", "correspondence", _index_takes_no_landmarks)


@dataclass(frozen=True)
class MorphOptions:
    """Every option of a morph, by group; frozen and checked when made.

    ``MorphOptions.from_flat({"uv_blend": 0.3, "frames": "1:24"})`` takes the flat names
    (``morph()``'s keywords, the manifest's keys); ``.flat()`` gives them back. Each step of the
    pipeline takes its own group (``options.shared_uv``, ``options.textures`` ...).
    """

    read: ReadOptions = field(default_factory=ReadOptions)
    match: CorrespondenceOptions = field(default_factory=CorrespondenceOptions)
    shared_uv: SharedUVOptions = field(default_factory=SharedUVOptions)
    textures: TextureOptions = field(default_factory=TextureOptions)
    animation: AnimationOptions = field(default_factory=AnimationOptions)
    run: RunOptions = field(default_factory=RunOptions)

    def __post_init__(self):
        for check in MORPH_CHECKS:
            problem = check(self) if callable(check) else _BY_NAME[check].problem(self.get(check))
            if problem:
                raise UsageError(problem)

    @classmethod
    def from_flat(cls, flat: Mapping[str, Any] | None = None, **more) -> MorphOptions:
        """From flat names; unknown names raise ``UsageError``, values are converted to each
        option's type (``frames`` from "START:END" or a pair) and checked."""
        values = {**(flat or {}), **more}
        unknown = sorted(set(values) - set(_BY_NAME))
        if unknown:
            raise UsageError(f"unknown morph option{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}; "
                             "see usdmorph morph --help for the names (dashes become underscores).")
        # frames first: its message came first before the table, and a script's typo there is common
        order = sorted(values, key=lambda n: n != "frames")
        groups: dict[str, dict] = {key: {} for key in GROUPS}
        for name in order:
            groups[_GROUP_OF[name]][name] = _BY_NAME[name].coerce(values[name])
        return cls(**{key: GROUPS[key](**kw) for key, kw in groups.items()})

    def get(self, name: str):
        return getattr(getattr(self, _GROUP_OF[name]), name)

    def flat(self) -> dict[str, Any]:
        """Every option by its flat name."""
        return {o.name: self.get(o.name) for o in MORPH_OPTIONS}

    def replace(self, **flat) -> MorphOptions:
        return MorphOptions.from_flat({**self.flat(), **flat})

    def digest_fields(self) -> dict[str, Any]:
        """The options that shape the result, in the canonical form the job digest hashes
        (frames as a list of two floats)."""
        out = {o.name: self.get(o.name) for o in MORPH_OPTIONS
               if o.spec.digest and (o.spec.digest_if is None or o.spec.digest_if(self))}
        out["frames"] = [float(v) for v in out["frames"]]
        return out

    def report(self) -> dict[str, dict[str, Any]]:
        """Every option by group, as the report lists them."""
        return {key: {o.name: (list(v) if isinstance(v := self.get(o.name), tuple) else v) for o in _table(cls)}
                for key, cls in GROUPS.items()}


# --- the verbs' own options -----------------------------------------------------------------------

@dataclass(frozen=True)
class CommonOptions:
    """What every verb takes: logging, progress, the traceback; never a batch row's."""

    GROUP = "logging"
    json: bool = option(False, cli="flag", per_row=False, help="print the report (batch: the summary) as JSON on stdout")
    log_level: str | None = option(None, choices=LOG_LEVELS, per_row=False,
                                   help="messages on stderr from this level up (default: info)")
    log_file: str | None = option(None, metavar="FILE", per_row=False,
                                  help="also append every message, with time and level, to FILE")
    quiet: bool = option(False, cli="flag", flags=("-q",), per_row=False,
                         help="only errors on stderr (--log-level error)")
    verbose: bool = option(False, cli="flag", flags=("-v",), per_row=False,
                           help="debug messages on stderr (--log-level debug)")
    no_progress: bool = option(False, cli="flag", per_row=False, help="no progress bar, even on a terminal")
    traceback: bool = option(False, cli="flag", per_row=False,
                             help="show the Python traceback of an error (for developers)")


COMMON_OPTIONS = _table(CommonOptions)


@dataclass(frozen=True)
class BatchOptions:
    """``usdmorph batch MANIFEST``."""

    GROUP = "batch"
    manifest: str = option("", cli="positional", required=True,
                           help="rows to morph (.json or .csv); relative paths are relative to it")
    workers: int | None = option(None, metavar="N", check=lambda v: v >= 1, problem="{flag} {value} must be at least 1.",
                                 help="rows at a time on this machine (default: the core count)")
    scheduler: str | None = option(None, metavar="ADDRESS",
                                   help="run the rows on this Dask distributed scheduler (tcp://host:8786)")
    local_cluster: int | None = option(None, metavar="N", check=lambda v: v >= 1,
                                       problem="{flag} {value} must be at least 1.",
                                       help="start a Dask LocalCluster of N workers and run the rows on it")
    threads: int | None = option(None, metavar="N", check=lambda v: v >= 1, problem="{flag} {value} must be at least 1.",
                                 help="threads per row (default: the core count / workers, at least 1)")
    force: bool = option(False, cli="flag", help="make every row again, even those whose output is up to date")
    dry_run: bool = option(False, cli="flag",
                           help="say what each row would do (make, skip, remake, refuse) and run nothing")
    retries: int = option(0, metavar="N", check=lambda v: v >= 0, problem="{flag} {value} must be 0 or more.",
                          help="try a failed row up to N more times (not when the inputs or options are wrong: exit "
                          "64-66, 73)")
    summary: str | None = option(None, metavar="FILE.json",
                                 help="write the summary here (default: <manifest>.summary.json beside it)")
    log_dir: str | None = option(None, metavar="DIR", help="each row's own log, at debug level, in DIR/rowNNNN.log")

    def __post_init__(self):
        if sum(x is not None for x in (self.workers, self.scheduler, self.local_cluster)) > 1:
            raise UsageError("choose one of --workers, --scheduler and --local-cluster.")
        _check_in_order(self, _table(BatchOptions), ("retries", "workers", "local_cluster", "threads"))


@dataclass(frozen=True)
class PreviewOptions:
    """``usdmorph preview STAGE -o SHEET.png``."""

    GROUP = "preview"
    stage: str = option("", cli="positional", required=True, help="a stage written by usdmorph morph")
    output: str = option("", flags=("-o",), required=True, help="the contact sheet (.png)")
    times: tuple = option((0.0, 0.25, 0.5, 0.75, 1.0), metavar="T,T,...", parse=parse_times,
                          cli_default="0,0.25,0.5,0.75,1",
                          help="where to render, as fractions of the frame range (default 0,0.25,0.5,0.75,1)")
    size: int = option(320, metavar="PX", check=lambda v: 16 <= v <= 4096, problem="{flag} {value} must lie in [16, 4096] pixels.",
                       help="side of each picture in pixels (default 320)")
    samples: int = option(16, metavar="N", check=lambda v: 1 <= v <= 4096, problem="{flag} {value} must lie in [1, 4096].",
                          help="samples per pixel (default 16)")
    view: str = option("three-quarter", choices=("front", "side", "top", "three-quarter"),
                       help="where the camera looks from (default: three-quarter)")
    lighting: str = option("sky", choices=("sky", "studio"),
                           help="sky: a uniform white sky, every surface shows exactly its colour (default); studio: a "
                           "dimmer sky and a sun, which shows the shape")
    frames_dir: str | None = option(None, metavar="DIR", help="also write each picture on its own: DIR/NN_frame<F>.png")
    threads: int = option(0, metavar="N", check=lambda v: v >= 0, problem="{flag} {value} must be 0 (all cores) or more.",
                          help="cap the renderer's threads (default: all cores)")
    force: bool = option(False, cli="flag", help="replace an existing sheet")

    def __post_init__(self):
        _check_in_order(self, _table(PreviewOptions), ("size", "threads", "samples", "view", "lighting"))


def _check_in_order(obj, table: tuple[Option, ...], names: tuple[str, ...]) -> None:
    by_name = {o.name: o for o in table}
    for name in names:
        problem = by_name[name].problem(getattr(obj, name))
        if problem:
            raise UsageError(problem)


def from_namespace(cls, args: argparse.Namespace):
    """A verb's options (``BatchOptions``, ``PreviewOptions``, ``MorphOptions``) from its parsed
    command line, converted and checked."""
    if cls is MorphOptions:
        return MorphOptions.from_flat({o.name: getattr(args, o.name) for o in MORPH_OPTIONS if o.spec.cli})
    return cls(**{o.name: o.coerce(getattr(args, o.name)) for o in _table(cls)})


# --- rendering the table as argparse parsers --------------------------------------------------------

_TYPES = {"int": int, "float": float}


def add_options(parser: argparse.ArgumentParser | argparse._ArgumentGroup, table, skip=()) -> None:
    """Add each option of ``table`` to ``parser`` (or an argument group) in its CLI form."""
    for o in table:
        s = o.spec
        if s.cli is None or o.name in skip:
            continue
        if s.cli == "positional":
            parser.add_argument(o.name, help=s.help)
        elif s.cli == "flag":
            parser.add_argument(*s.flags, o.flag, action="store_true", help=s.help)
        elif s.cli == "switch":
            for flag, const, text in s.switches:
                parser.add_argument(flag, dest=o.name, action="store_const", const=const, default=o.default, help=text)
        else:
            default = s.cli_default if s.cli_default is not None else o.default
            kw: dict[str, Any] = {"help": s.help, "default": default}
            if s.choices is not None:
                kw["choices"] = list(s.choices)
            if o.type in _TYPES:
                kw["type"] = _TYPES[o.type]
            if s.metavar:
                kw["metavar"] = s.metavar
            if s.required:
                kw["required"] = True
            if s.repeat:
                kw["action"] = "append"
                kw["default"] = None
            parser.add_argument(*s.flags, o.flag, **kw)


def add_common(parser: argparse.ArgumentParser, json: str | None = "print the report as JSON on stdout") -> None:
    """The options every verb shares, and ``--version``; ``json``: what ``--json`` prints (None:
    the verb has no ``--json``)."""
    g = parser.add_argument_group("logging")
    if json:
        g.add_argument("--json", action="store_true", help=json)
    add_options(g, COMMON_OPTIONS, skip=("json",))
    parser.add_argument("--version", action="version", version=f"usdmorph {__version__}")


MORPH_EPILOG = """exit codes: 0 ok, 1 some batch rows failed, 33 input needs more memory than allowed, 64 usage,
65 bad input data, 66 missing input, 70 internal error, 73 output cannot be created, 74 write failed,
75 output locked by another run, 130 interrupted, 143 terminated.
other verbs: usdmorph batch MANIFEST (many pairs), usdmorph preview STAGE -o SHEET.png (pictures)."""


def morph_parser() -> argparse.ArgumentParser:
    """The ``usdmorph morph`` command line (a batch row is checked with it too)."""
    p = argparse.ArgumentParser(
        prog="usdmorph [morph]",
        description="Morph the mesh in SOURCE into the mesh in TARGET (any two textured meshes: of one topology, "
        "or of two, matched on the surface, with --landmarks where parts differ) and write a USD stage with "
        "time-sampled points, one shared UV map and cross-faded warped textures.",
        epilog=MORPH_EPILOG,
    )
    p.add_argument("source", help="source USD layer (.usda/.usdc/.usd/.usdz)")
    p.add_argument("target", help="target USD layer (may be the same file as SOURCE)")
    p.add_argument("-o", "--output", required=True,
                   help="output stage (.usdc/.usda/.usd); textures go in <stem>_textures/<set>/ beside it")
    for cls in GROUPS.values():
        add_options(p.add_argument_group(cls.GROUP), _table(cls))
    add_common(p)
    return p


def batch_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="usdmorph batch",
        description="Morph every pair a manifest lists (JSON: a list of objects; CSV: a header and a row per pair; keys "
        "source, target, output and any morph option by its long name, e.g. frames, source_prim). Each row runs as its "
        "own usdmorph morph process; a failing row does not stop the others.",
        epilog="exit codes: 0 every row made or up to date, 1 some rows failed (see the summary), 64 bad manifest "
        "or options, 66 no manifest, 130 interrupted, 143 terminated.",
    )
    add_options(p, _table(BatchOptions))
    add_common(p, json="print the summary as JSON on stdout")
    return p


def preview_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="usdmorph preview",
        description="Render a morph stage at several times, from a camera framing the whole morph, into one contact "
        "sheet (Mitsuba 3, on the CPU, no display or GPU). Shading follows the stage: the warped textures, mixed by "
        "the time-sampled weight, on a diffuse surface under a uniform white sky.",
    )
    add_options(p, _table(PreviewOptions))
    add_common(p, json=None)
    return p


# --- batch manifest rows ------------------------------------------------------------------------

#: the keys every manifest row needs (the morph command's positionals and -o)
ROW_REQUIRED = ("source", "target", "output")
_TRUE, _FALSE = {"true", "1", "yes", "on"}, {"false", "0", "no", "off", ""}


def manifest_keys() -> dict[str, tuple[Option, str]]:
    """Every key a manifest row may hold, with its option and the CLI flag it becomes: the
    names of the morph options a row may set, and ``float`` / ``half`` for the two spellings of
    ``half``."""
    out = {}
    for o in MORPH_OPTIONS:
        if o.spec.cli is None or not o.spec.per_row:
            continue
        if o.spec.cli == "switch":
            for flag, _v, _h in o.spec.switches:
                out[flag.lstrip("-").replace("-", "_")] = (o, flag)
        else:
            out[o.name] = (o, o.flag)
    return out


def row_arguments(record: Mapping[str, Any], absolute: Callable[[Any], str], where: str) -> list[str]:
    """A manifest row's options (every key but source, target, output) as morph command-line
    arguments, in the row's order; raises ``UsageError`` naming ``where``."""
    keys = manifest_keys()
    batch_sets = ({o.name for o in COMMON_OPTIONS} | {"version", "help"}
                  | {o.name for o in MORPH_OPTIONS if o.spec.cli and not o.spec.per_row})
    args: list[str] = []
    for key, value in record.items():
        if key in ROW_REQUIRED:
            continue
        if key in batch_sets:
            raise UsageError(f"{where} sets {key!r}, which the batch sets for every row; drop it from the row.")
        entry = keys.get(key)
        if entry is None:
            raise UsageError(f"{where} has an unknown option {key!r}; use the long names of usdmorph morph --help "
                             "without the dashes (source_prim, frames, texture_size, ...).")
        o, flag = entry
        if o.spec.cli in ("flag", "switch"):
            text = str(value).strip().lower()
            if text not in _TRUE | _FALSE:
                raise UsageError(f"{where}: {key} is a flag; write true or false, not {value!r}.")
            if text in _TRUE:
                args.append(flag)
            continue
        if value is None or str(value).strip() == "":
            continue  # an empty cell: the default
        if key == "frames" and isinstance(value, list) and len(value) == 2:
            value = f"{value[0]}:{value[1]}"
        if o.spec.repeat:  # a list (JSON) or one cell of comma-separated values (CSV)
            for item in value if isinstance(value, list) else [value]:
                args += [flag, str(item)]
            continue
        args += [flag, absolute(value) if o.spec.path else str(value)]
    return args
