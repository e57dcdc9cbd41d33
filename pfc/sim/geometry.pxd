# Cython's view of geometry.py when setup.py compiles it (an "augmenting" .pxd): the functions
# the simulator calls every tick as cpdef, so that calls between them are C calls (each is still
# a Python function to every caller outside), and the constants as C doubles.

cdef double RADIANS

cpdef tuple direction(double bearing)
cpdef double tenths(double v)
cpdef list cast_rays(segments, rays, double max_range, double x, double y, front, double spread=*)
cpdef list corners(double x, double y, double heading, size, front=*)
cpdef bint inside(double px, double py, polygon)
cpdef bint _inside_any(double x, double y, obstacles, boxes)
cpdef list boxed_within(segments, double x, double y, double r)
cpdef bint footprint_hits(segments, obstacles, double x, double y, double heading, size, front=*, boxes=*)
cpdef double point_segment(double px, double py, double x0, double y0, double x1, double y1)
cpdef double clearance(segments, double x, double y, double heading, size)
cpdef bint _segment_meets_box(double u0, double v0, double u1, double v1, double hw, double hl)
