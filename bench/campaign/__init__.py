"""The fault campaign's parts (bench/faults.py runs them): `mix` draws what a run injects
from a seed, `station` is the ground station, `run` starts the processes and carries the
faults out, `checks` judges how the run ended."""
