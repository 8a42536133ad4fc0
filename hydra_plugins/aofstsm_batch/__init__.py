"""aofstsm's Hydra plugins, one thing per module: the sweeper ``batch`` (``sweeper.py``: the
grid, streamed in batches), the launcher ``batch`` (``launcher.py``: a batch of jobs to kernel
calls and rows), the job composer they share (``composer.py``: Hydra's composition, done once per
group choice) and the Optuna sweeper ``aofstsm_optuna`` (``optuna_trials.py``)."""
