//! Checks independent of the contact solver: exact triangle–triangle intersection between
//! non-adjacent cloth triangles, and the clearance of cloth vertices to the colliders.
