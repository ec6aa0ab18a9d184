"""The shape over time: the path of the points between the two ends (``path.py``)."""
