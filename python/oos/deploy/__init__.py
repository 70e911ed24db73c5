"""Running oos nodes as child processes: what `oos demo`, the multi-process tests and the
benchmarks use to start `oos exec`, `oos sim` and `oos link` on loopback (`processes`)."""
