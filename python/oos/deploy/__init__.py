"""Running oos nodes as processes and on several hosts.

`processes` starts `oos exec`, `oos sim`, `oos link` ... as child processes (`oos demo`, the
multi-process tests, the benchmarks). `router` is `oos router`, a Zenoh router. A deployment
file (`deployment`) says which nodes run on which host; `layout` places it on this machine
or in one network namespace per host (`netns`) and gives each node its command line;
`supervisor` runs it (`oos deploy up|netns`) and removes what a run left (`oos deploy
down`); `topology` draws it; `fleet_demo` is `make demo-fleet`."""
