"""Procedural meshes: seeded shape and frame generators that stand in for data the project cannot ship.

Everything here is generated from seeds (no downloads); what a DataModule builds from it is
labelled as such (``data_source == "stand-in"``, or ``"procedural"`` for the general corpus), never as
real data. The DataModules that serve these meshes live one level up, in :mod:`lit_meshwm.data`.

- :mod:`~lit_meshwm.data.procedural.synthetic`: tiny shapes for tests (icosphere, torus, grid patch) and
  smooth random deformations (the debug set).
- :mod:`~lit_meshwm.data.procedural.hand`: the Hand (MANO) stand-in: its template with MANO's counts, skeleton,
  skinning weights, pose / shape sampling and posing.
- :mod:`~lit_meshwm.data.procedural.hand_silhouette`: the flat 2D grid the hand template is inflated from.
- :mod:`~lit_meshwm.data.procedural.asiadragon`: the Asiadragon stand-in: a 959-vertex dragon-like tet mesh,
  its skinning data and its spine-skinned deformations.
- :mod:`~lit_meshwm.data.procedural.asiadragon_body`: the dragon's body (tubes, implicit function) and its
  tetrahedralisation.
- :mod:`~lit_meshwm.data.procedural.shapes`: the general corpus's eleven shape families, one mesh of a family
  (``make_mesh``) and the seeded, checked meshes of one split (``generate_split``).
- :mod:`~lit_meshwm.data.procedural.primitives`: connectivities (spheres, torus grids, discs) and smooth random
  deformations the families are built from.
- :mod:`~lit_meshwm.data.procedural.sdf`: signed distance primitives and marching tetrahedra (implicit surfaces).
- :mod:`~lit_meshwm.data.procedural.surface`: the corpus's surface checks (``mesh_problems``,
  ``surface_stats``) and repairs.
"""
