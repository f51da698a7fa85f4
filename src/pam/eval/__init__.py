"""The paper's evaluation protocol: per-frame metrics, first-fire delay, multi-day runs."""
