# SPDX-License-Identifier: MIT
"""Host program with the system gcc/g++ (toolchain.md §3.3)."""

from SCons.Script import AlwaysBuild, Default, DefaultEnvironment

env = DefaultEnvironment()
for key in ("CC", "CXX", "AS", "AR", "RANLIB", "LINK"):
    if key in env:
        del env[key]
for tool in ("gcc", "g++", "gnulink", "ar", "as"):
    env.Tool(tool)

program = env.BuildProgram()
AlwaysBuild(env.Alias("size", program, env.VerboseAction("size $SOURCE", "Calculating size $SOURCE")))
Default([program])
