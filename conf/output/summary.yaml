# Metrics only (summary/), no time series: the setting for large sweeps.
timeseries: false
decimation: 1
