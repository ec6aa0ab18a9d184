"""Any two meshes: a surface correspondence from the source onto the target.

``surface``: closest points on a triangle mesh (libigl's AABB). ``landmarks``: the user's
point pairs, read, checked and snapped. ``align``: the similarity (rotation, scale, move) that
puts the source on the target. ``fit``: the non-rigid fit of a proxy of the source, spread
to every vertex and projected onto the target. ``wrap``: the target seen through the source's
topology (its points and UVs at the source's corners), which the rest of the pipeline morphs
like a mesh of one topology.
"""
