"""Data shipped with lfd-env: MJCF models (``pr2/``, props) and demonstrations (``demos/``).

Installed as the package ``lfd_env.assets``; find files with :func:`lfd_env.paths.asset_path`.
"""
