"""Planning with a learned transition model (Sec. III-D, Alg. 1 and 2 of the paper).

* :mod:`.search`   -- the pure breadth-first search over predicted states (no torch, no simulator)
* :mod:`.symbolic` -- predicate logits -> truth vector, state key, confidence; goals as index masks
* :mod:`.sampler`  -- Alg. 1: next-state candidates of a node, for Ours (pixel maps) and DAF (sampled points)
* :mod:`.observe`  -- a live simulator frame -> the model's input batch
* :mod:`.planner`  -- load a checkpoint, encode, search; :mod:`.execute` runs a plan in the simulator
* :mod:`.run`      -- ``gentp plan``; :mod:`.evaluate` -- ``gentp eval`` and ``gentp eval search-time``
"""
