# Time series at every 10th sample (10 ms at dt = 1e-3): a tenth of the disk for plots.
timeseries: true
decimation: 10
