"""Robot description in: the tasks file and the URDF, robot files, the Pinocchio-on-CasADi bridge, and the
symbolic dynamics and tasks (2)-(4), (10)."""
