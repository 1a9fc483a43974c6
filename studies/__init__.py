"""Studies: configs, sweeps, datasets, metrics, reports and the ``landsight`` CLI."""
