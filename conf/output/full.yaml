# Keep every sample of the time series (timeseries/ in the results), plus the summary row.
timeseries: true
decimation: 1
