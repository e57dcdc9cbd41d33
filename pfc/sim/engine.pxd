# Cython's view of engine.py when setup.py compiles it (an "augmenting" .pxd): `Simulation` as
# an extension type, so that the tick reads and writes its pose and counters as C fields, not
# as entries of an instance dict. Every field is `public`: Python code reads and sets them as
# before. A field added to Simulation.__init__ must be declared here too, or the compiled class
# refuses it (tests/test_compiled.py runs both builds).

from pfc.sim.geometry cimport boxed_within, cast_rays, clearance, direction, footprint_hits, point_segment, tenths

cdef class Simulation:
    cdef public object pkg, t, world, seed, rng, profile, controller, recorder, arbiter, grid
    cdef public object footprint, last_move, decision, trail, record, _spare, _random
    cdef public double x, y, heading, period, track, travel, reach, path, min_clear
    cdef public long ticks, collisions, blocked_ticks, blocked_run, wedged_after, reversals
    cdef public bint in_contact, blocked, wedged
    cdef public list _ranges, _landmarks, _rays, _plan
    cdef public dict _command
    cdef public tuple _near
    cdef public double _spread, _near_radius

    # the tick's own calls, made through the type's table of methods; each is still a method
    # that Python code calls as before
    cpdef double gauss(self, double sigma)
    cpdef dict readings(self, near)
    cpdef list distance_readings(self, distances, double lo, double hi)
    cpdef list receivers(self, receivers, front)
    cpdef motion(self, command, strides)
    cpdef bint hits(self, near, double x, double y, double heading)
    cpdef move(self, command, strides, near)
    cpdef tuple resolve(self, near, double x1, double y1, double h1)
    cpdef list nearby(self)
    cpdef contact(self, near)
    cpdef _clearance(self, near)

# constants as C doubles
cdef double TWOPI, DEGREES, MARGIN
