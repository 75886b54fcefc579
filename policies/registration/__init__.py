"""Registration: thin-plate splines and bidirectional TPS-RPM. Pure numpy/scipy."""
