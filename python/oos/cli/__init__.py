"""The `oos` command: one module per subcommand, wired and error-mapped in `main`."""
