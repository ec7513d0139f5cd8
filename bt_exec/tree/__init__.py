"""The executive's behaviour tree (paper Fig. 1): one module per concept,
assembled by `bt_exec.tree.build`."""
