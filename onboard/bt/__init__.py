"""Behaviour trees: BehaviorTree.CPP v4 XML loaded onto py_trees (thesis §4.3)."""
