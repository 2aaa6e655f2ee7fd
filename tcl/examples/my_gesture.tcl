# my_gesture.tcl -- how to write your own gesture: a Tcl procedure that groups a few trajectory
# commands, with -option arguments and defaults, documented so that olga::help shows it.
#
#     olga run tcl/examples/my_gesture.tcl        (or: source it in the console, then `greet`)
#
# Building blocks (olga::help <name> for each):
#   olga::traj name {t0 v0 t1 v1 ...}   a trajectory: time-value pairs, times from now
#   olga::move                          the same, skipped if the character lacks the parameter
#   olga::stroke name value -rise -hold -back -overshoot   go, hold, come back
#   olga::pulse name {t v ...}          an additive shape that ends on 0 (nods, beats)
#   olga::effort e                      {speed .. amplitude .. overshoot ..} for effort e
#   olga::armpose / olga::gazepose      joint values that point or look at a target (IK)
# and every template: point, nod, smile, lookat, ...

proc greet args {
    # A friendly greeting: look at the viewer, smile, a small bow of the head, a wave.
    olga::options $args {-effort 0.5 -wave 1}
    set ef [olga::effort $effort]
    set k [dict get $ef amplitude]
    lookat camera -duration 0.4
    smile -intensity [expr {0.7 * $k}] -duration 2.2
    # the bow: down in 0.35 s (faster with effort), held, back up
    olga::pulse neck_pitch [list 0.35 [expr {-12 * $k}] 0.7 [expr {-12 * $k}] 1.2 0] \
        -timescale [expr {1.0 / [dict get $ef speed]}]
    olga::pulse eyebrow_raise {0.2 40 0.8 30 1.2 0} -scale $k
    set length 2.2
    if {$wave} {
        # the wave starts after the bow: olga::at schedules it on the animation clock
        olga::at 0.9 [list wave -times 2 -effort $effort]
        set length [expr {max($length, 0.9 + 2.6)}]
    }
    return $length
}
olga::doc greet "?-effort e? ?-wave 0|1?" {
Greet the viewer: look at the camera, smile, bow the head a little and (with `-wave 1`, the
default) wave.  An example of a user-defined gesture: see tcl/examples/my_gesture.tcl.
}

# when run as a script (olga run tcl/examples/my_gesture.tcl), show it once
if {[info exists ::argv0] && [file tail $::argv0] eq "my_gesture.tcl"} {
    greet -effort 0.7
}
