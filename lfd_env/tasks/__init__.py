"""Tasks: one module per task family (knots, shirt, plate, bottle)."""

# Importing the modules declares their tasks in the catalogue (lfd_env.catalogue), in this order.
from lfd_env.tasks import knots  # noqa: E402,F401
from lfd_env.tasks import clove  # noqa: E402,F401
from lfd_env.tasks import shirt  # noqa: E402,F401
from lfd_env.tasks import plate  # noqa: E402,F401
