"""The grid game of the paper: one package per stage, in the order the data flows.

``model`` (scenario, cells, transition systems, matrix games) -> ``solve`` (GR(1) specification, synthesis on BDDs or bit-packed sets) -> ``check`` (independent certificates) -> ``control`` (automata, saved strategies, continuous control, simulation) -> ``report`` (the files and lines a command writes)."""
