"""Demonstration files: format, loader, recorder."""
