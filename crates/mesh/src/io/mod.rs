//! Mesh readers and writers (OBJ, PLY, OFF, STL). Filled in by the I/O work.
