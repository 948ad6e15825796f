"""``gentp report``: the paper's Tables I-IV and figures from results already on disk.

Reads ``summary.json`` / ``trials.jsonl`` (``gentp eval``) and ``search_time.json``
(``gentp eval search-time``); never runs a search, a model or the simulator.
"""
