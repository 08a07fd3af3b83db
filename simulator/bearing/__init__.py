"""The big-end bearing: film models (closed forms, finite FD-impedance table, their
Jacobians), the FD Reynolds solver and its in-the-loop film, asperity and hard contact,
wear and clearance growth, Booker's mobility orbit."""
