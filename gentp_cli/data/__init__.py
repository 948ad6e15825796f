"""Datasets: HDF5 shards with a manifest, their generators, sharding across workers, the reader.

- :mod:`.schema`: names, versions and the on-disk layout (one place).
- :mod:`.snapshot`: one time point of the simulator as arrays (frame, bodies, labels).
- :mod:`.scenes`: the random static scenes of the pretraining set.
- :mod:`.coverage`: where those scenes put objects, and task specs that start one elsewhere.
- :mod:`.pretrain`, :mod:`.explore`: one shard of each dataset kind; :mod:`.generate` runs them.
- :mod:`.shards`: the shard plan, workers, resume and the progress bar.
- :mod:`.manifest`, :mod:`.h5io`: the manifest and deterministic HDF5 writing.
- :mod:`.reader`: the one reader that training uses; :mod:`.labels` recomputes labels.
- :mod:`.inspection`, :mod:`.merge`: ``gentp data inspect`` and ``gentp data merge``.
"""
