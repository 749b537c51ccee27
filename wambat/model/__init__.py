"""The world model: the flying objects, the arm, their impact and the object's flight.

- `objects`: the objects of Fig. 4(a) and their moments of inertia;
- `arm`: the WAM's URDF in Pinocchio, the planar closed forms derived from it, the IK, and
  the Pinocchio reference the closed forms are tested against;
- `impact`: planar frictional impact in closed form (Sections 2 and 5.2);
- `flight`: projectile flight under drag and Magnus, eq. (35), in closed form and by RK4.

Nothing here imports perception, estimation, planning or anything beside the pipeline.
"""
