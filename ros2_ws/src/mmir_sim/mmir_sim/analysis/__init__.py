"""Model versus measurement: compare, localise the misfit, fit and rank effects."""
