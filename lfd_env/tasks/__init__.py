"""Tasks: one module per task family (knots, shirt, plate, bottle)."""
