"""rerun logging: the one place that knows entity paths and timelines."""
