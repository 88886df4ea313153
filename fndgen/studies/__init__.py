"""The paper's studies on top of the simulation: Sim #3 scaling, stability maps, Section VI, the report."""
