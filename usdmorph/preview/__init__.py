"""Pictures of a morph: the contact sheet (``render.py``, Mitsuba 3), the stage read for it
(``usd_scene.py``), the UV layouts drawn over textures (``pictures.py``) and the debug
pictures of a run (``debug_images.py``)."""

from .render import contact_sheet

__all__ = ["contact_sheet"]
