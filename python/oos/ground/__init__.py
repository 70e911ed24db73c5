"""A ground station: telecommands and queries to the executive (`station`) and the
collection of its telemetry in `seq` order (`watcher`), for the `oos ground` and `oos demo`
commands and for anyone writing their own ground software."""
