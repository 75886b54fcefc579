"""Scripted demonstrators: privileged policies that read the object state."""
