# SPDX-License-Identifier: MIT
"""tofprox: detect objects near a robot arm with a miniature time-of-flight sensor.

See README.md for the quick start. The package follows the data flow:
``protocol`` (generated wire format) → ``link``/``device`` (serial sensor) →
``robot`` (UR5 or simulator) → ``method`` (reference model and detector) →
``sweep``/``live``/``evaluate`` and the ``cli``.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
