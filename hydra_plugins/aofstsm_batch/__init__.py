"""aofstsm's Hydra plugins: the batch launcher and sweeper (``batch_launcher.py``)."""
