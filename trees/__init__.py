"""Mission trees composed from skills (`registry` names them: clear_wire, survey). May import
skills and py_trees only."""
