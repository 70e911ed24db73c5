"""The subcommands of `oos`, one module each, in the order `oos --help` lists them."""

from types import ModuleType

from executive.commands import demo, ground, nodes, onboard, planning, replay, workspace

COMMANDS: list[ModuleType] = [demo, planning, onboard, nodes, ground, replay, workspace]
