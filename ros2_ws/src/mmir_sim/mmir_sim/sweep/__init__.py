"""Design sweeps: the model at every combination of parameter values (mmir-model sweep)."""
