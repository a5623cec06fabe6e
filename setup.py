"""Build the optional compiled RK4 step (everything else is in pyproject.toml).

``wig_gym/physics/_rk4.c`` is the single env's hot path in C. It is optional: where it
cannot be compiled (no C compiler) the install still succeeds and the pure-Python step,
which gives bit-identical results, is used instead (``wig_gym.physics.STEP_BACKEND``).
"""

import sys

from setuptools import Extension, setup

# Bit-identity with the Python/NumPy paths: no FMA contraction, and sin/cos called as
# themselves (GCC would otherwise merge them into sincos).
FLAGS = [] if sys.platform == "win32" else [
    "-O2", "-ffp-contract=off", "-fno-builtin-sin", "-fno-builtin-cos", "-fno-builtin-sincos",
]

setup(
    ext_modules=[
        Extension("wig_gym.physics._kernel", ["wig_gym/physics/_kernel.c"],
                  extra_compile_args=FLAGS, optional=True),
    ],
)
