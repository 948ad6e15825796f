"""``gentp experiment reproduce`` and ``gentp quickstart``: the whole pipeline as a resumable chain."""
