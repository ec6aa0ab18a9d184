"""Many morphs: batch manifests (``manifest.py``), the row protocol (``rows.py``) and the
executors, a local pool or a Dask cluster (``farm/batch.py``)."""
