"""firedrop: optimal dive-release-recover payload drops for firefighting multicopters.

This package holds only the command line; the work lives in ``planner``,
``schemas``, ``server`` and ``viewer``.
"""

__version__ = "0.1.0"
