"""Mission trees composed from skills (`registry` names them: clear_wire, survey) and tree files:
BehaviorTree.CPP v4 XML built into the same behaviours (`xml_tree`, with the node `palette`;
`clear_wire.xml` is clear_wire). May import skills, models.errors and py_trees only."""
