# base.tcl -- building blocks of gesture and expression templates.
#
# A template is a Tcl procedure that issues a few `olga::traj` commands at once (time-value
# lists, times relative to now); the mixer plays them.  These helpers make templates short and
# make them work on any character: a parameter the character lacks is skipped, never an error.
#
# Effort (0..1) changes how a movement is made, not only its size: a higher effort rises
# faster, goes further and overshoots its goal before settling (see olga::effort).

proc ::olga::move {name keys args} {
    # olga::traj, except that a parameter the character lacks is skipped (returns "").
    if {![olga::hasparam $name]} {
        return ""
    }
    olga::traj $name $keys {*}$args
}
olga::doc olga::move "name keys ?-interp linear|smooth|step? ?-mode set|add? ?-layer L? ?-priority P?" {
Start a trajectory like `olga::traj`, but do nothing (and return "") if the character on stage
has no parameter `name`.  Templates use it so that a gesture written for Olga also runs on a
character with fewer parameters (the test head has only jaw, lips and eyelids).
}

proc ::olga::effort {effort} {
    # How effort shapes a movement: {speed s amplitude a overshoot o}.
    if {![::olga::IsNumber $effort]} {
        return -code error -errorcode [list OLGA BadEffort $effort] \
            "expected an effort between 0 and 1 but got \"$effort\""
    }
    set e [expr {min(1.0, max(0.0, double($effort)))}]
    return [dict create \
        speed [expr {0.6 + 0.9 * $e}] \
        amplitude [expr {0.7 + 0.6 * $e}] \
        overshoot [expr {0.25 * $e * $e}]]
}
olga::doc olga::effort "effort" {
The shape of a movement made with `effort` (0 = lax, 0.5 = normal, 1 = emphatic), as a dict:

- `speed`: 0.6 .. 1.5, divides the rise time (a rise of `-duration` seconds at effort 0.5 takes
  `duration / 1.05` s, at effort 1 `duration / 1.5` s);
- `amplitude`: 0.7 .. 1.3, multiplies the size of the movement;
- `overshoot`: 0 .. 0.25, the fraction of the way by which the movement passes its goal before
  settling back onto it.
}

proc ::olga::stroke {name value args} {
    # Go to a value (optionally overshooting), hold it, come back.
    olga::options $args {-rise 0.4 -hold 0.5 -back 0.5 -overshoot 0.0 -mode set -layer gesture -rest {}}
    if {![olga::hasparam $name]} {
        return ""
    }
    if {$mode eq "add"} {
        set from 0.0
    } else {
        set from [olga::held $name]
    }
    if {$rest eq ""} {
        set rest $from
    }
    set rise [expr {max(0.02, double($rise))}]
    if {$overshoot > 0.005 && abs($value - $from) > 1e-6} {
        set peak [expr {$from + ($value - $from) * (1.0 + $overshoot)}]
        set t [expr {1.3 * $rise}]
        set keys [list [expr {0.8 * $rise}] $peak $t $value]
    } else {
        set t $rise
        set keys [list $t $value]
    }
    if {$back >= 0} {
        if {$hold > 0} {
            set t [expr {$t + $hold}]
            lappend keys $t $value
        }
        lappend keys [expr {$t + max(0.02, double($back))}] $rest
    }
    olga::traj $name $keys -interp smooth -mode $mode -layer $layer
}
olga::doc olga::stroke "name value ?-rise s? ?-hold s? ?-back s? ?-overshoot f? ?-mode set|add? ?-layer L? ?-rest value?" {
Move parameter `name` to `value` in `-rise` seconds, hold it `-hold` seconds, and take it back
in `-back` seconds to `-rest` (default: where it was set before, without offsets; 0 for
`-mode add`).  `-back -1` stays at `value`.  With `-overshoot f` the movement passes the goal
by `f` of the way at 0.8 of the rise and settles on it at 1.3 of the rise.  Skipped if the
character has no such parameter.  Returns the trajectory's id.
}

proc ::olga::pulse {name keys args} {
    # An additive shape {t v ...} on a parameter that starts and ends at 0.
    olga::options $args {-scale 1.0 -timescale 1.0 -layer gesture}
    if {![olga::hasparam $name]} {
        return ""
    }
    set out {}
    foreach {t v} $keys {
        lappend out [expr {$t * $timescale}] [expr {$v * $scale}]
    }
    olga::traj $name $out -interp smooth -mode add -layer $layer
}
olga::doc olga::pulse "name keys ?-scale f? ?-timescale f? ?-layer L?" {
Add a shape to parameter `name`: `keys` are `{t v ...}` offsets (end the list on 0 so the
offset goes away), scaled in size by `-scale` and in time by `-timescale`, played smoothly in
`-mode add` on layer `-layer` (default `gesture`).  Nods, shakes and beats are pulses: they add
to whatever sets the head (speech, `lookat`, idle life).
}

proc ::olga::Side {pose} {
    # left or right: which arm a pose dict {param value ...} moves.
    foreach name [dict keys $pose] {
        if {[string match *_left* $name]} {
            return left
        }
        if {[string match *_right* $name]} {
            return right
        }
    }
    return right
}

proc ::olga::Arms {arm} {
    # The arms named by -arm: left, right, both, none.
    switch -- $arm {
        left - right {return [list $arm]}
        both {return {left right}}
        none {return {}}
        default {
            return -code error -errorcode [list OLGA BadArm $arm] \
                "bad arm \"$arm\": must be left, right, both, or none"
        }
    }
}

proc ::olga::Publish {names} {
    # Import ::olga::name into the global namespace for each name not taken there.
    foreach name $names {
        if {[info commands ::$name] eq ""} {
            namespace eval :: [list namespace import ::olga::$name]
        }
    }
}
