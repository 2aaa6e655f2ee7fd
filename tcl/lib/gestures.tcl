# gestures.tcl -- the template gestures: point, wave, nod, shake, shrug, beat, think, listen,
# lookat, blink.
#
# Each is a procedure `name ?target? ?-option value ...?` that issues its trajectories at once
# (they start now, play in the mixer and end by themselves) and returns the gesture's length in
# seconds.  Arms and gaze are set on layer `gesture` and brought back to where they were; head
# nods, shakes and beats are additive pulses, so they ride on speech and on `lookat`.  Pointing,
# waving and the hand in `think` compute the arm pose by inverse kinematics (olga::armpose), so
# they work for any target and any character with arms.  Parameters a character lacks are
# skipped.  The procedures live in ::olga and are imported into the global namespace, so that
# `point right` works in scripts and in speech marks.
#
# Angles in degrees, times in seconds; effort 0..1 (see olga::effort).

namespace eval ::olga {
    namespace export point wave nod shake shrug beat think listen lookat blink
}

# ---------------------------------------------------------------------------- gaze

proc ::olga::lookat {target args} {
    olga::options $args {-duration 0.5 -head 0.6 -hold -1 -effort 0.5}
    set ef [olga::effort $effort]
    set duration [expr {max(0.1, $duration / [dict get $ef speed])}]
    # eyes first (the head where it is), then the head, the eyes counter-turning onto the target
    set eyes [olga::gazepose -head 0 -- $target]
    set full [olga::gazepose -head $head -- $target]
    set te [expr {max(0.08, 0.25 * $duration)}]
    set hold [expr {double($hold)}]
    foreach name {gaze_yaw gaze_pitch neck_yaw neck_pitch} {
        if {![dict exists $full $name]} {
            continue
        }
        set was [olga::held $name]
        set goal [dict get $full $name]
        if {[string match gaze_* $name]} {
            set keys [list $te [dict get $eyes $name] $duration $goal]
        } else {
            set keys [list [expr {0.4 * $te}] $was $duration $goal]
        }
        if {$hold > 0} {
            lappend keys [expr {$duration + $hold}] $goal
        }
        if {$hold >= 0} {
            lappend keys [expr {2 * $duration + $hold}] $was
        }
        olga::traj $name $keys -interp smooth -layer gesture
    }
    if {$hold >= 0} {
        return [expr {2 * $duration + $hold}]
    }
    return $duration
}
olga::doc olga::lookat "target ?-duration s? ?-head share? ?-hold s? ?-effort e?" {
Look at a target: the eyes move first (in a quarter of the time), then the head turns `-head`
(0..1, default 0.6) of the way while the eyes turn back onto the target.  `target`: a direction
(`left`, `right`, `up`, `down`, `forward`), `{azimuth elevation}` in degrees, a scene point
`{x y z}` in mm, a named target (`olga::target`), a landmark (`hand_tip_right`), or `camera`.
`-duration` 0.5 s at effort 0.5; `-hold s` looks back where it looked before after `s`
seconds (default -1: keep looking).  Returns the length in seconds.

    lookat camera
    lookat {30 10} -hold 1.0
    olga::target oven {400 -150 500}; lookat oven
}

proc ::olga::blink args {
    olga::options $args {-duration 0.25 -eye both -amount 100}
    switch -- $eye {
        both {set names {eyelid_closure}}
        left {set names {eyelid_closure_left}}
        right {set names {eyelid_closure_right}}
        default {
            return -code error -errorcode [list OLGA BadEye $eye] \
                "bad eye \"$eye\": must be both, left, or right"
        }
    }
    if {$eye eq "both" && ![olga::hasparam eyelid_closure]} {
        set names {eyelid_closure_left eyelid_closure_right}
    }
    set s [expr {double($duration) / 0.25}]
    foreach name $names {
        olga::pulse $name {0.07 1.0 0.11 1.0 0.25 0.0} -scale $amount -timescale $s
    }
    return $duration
}
olga::doc olga::blink "?-duration s? ?-eye both|left|right? ?-amount percent?" {
Blink (or wink with `-eye left|right`): the lids close in 0.07 s, stay closed 0.04 s and open
in 0.14 s (`-duration` 0.25 s scales all three).  Additive: it closes the lids from wherever
they are.  Idle life blinks by itself as well (`olga::idle`).
}

# ---------------------------------------------------------------------------- head

proc ::olga::nod args {
    olga::options $args {-times 2 -amplitude 10 -duration 0.45 -effort 0.5}
    set times [olga::Count -times $times 1 100]
    set ef [olga::effort $effort]
    set a [expr {$amplitude * [dict get $ef amplitude]}]
    set p [expr {$duration / [dict get $ef speed]}]
    set keys {}
    for {set i 0} {$i < $times} {incr i} {
        set decay [expr {pow(0.7, $i)}]
        lappend keys [expr {($i + 0.45) * $p}] [expr {-$a * $decay}]
        lappend keys [expr {($i + 0.9) * $p}] [expr {(0.15 + [dict get $ef overshoot]) * $a * $decay}]
    }
    set end [expr {$times * $p + 0.15}]
    lappend keys $end 0.0
    olga::pulse neck_pitch $keys
    return $end
}
olga::doc olga::nod "?-times n? ?-amplitude deg? ?-duration s? ?-effort e?" {
Nod `-times` times (default 2): the chin goes down `-amplitude` degrees (default 10, each nod
70 % of the one before) and back up a little past the start, `-duration` seconds per nod.
Additive on `neck_pitch`: it nods from wherever the head looks.  Effort makes it faster,
deeper and rebound more.
}

proc ::olga::shake args {
    olga::options $args {-times 2 -amplitude 12 -duration 0.5 -effort 0.5}
    set times [olga::Count -times $times 1 100]
    set ef [olga::effort $effort]
    set a [expr {$amplitude * [dict get $ef amplitude]}]
    set p [expr {$duration / [dict get $ef speed]}]
    set keys {}
    for {set i 0} {$i < $times} {incr i} {
        set decay [expr {pow(0.75, $i)}]
        lappend keys [expr {($i + 0.25) * $p}] [expr {$a * $decay}]
        lappend keys [expr {($i + 0.75) * $p}] [expr {-$a * $decay}]
    }
    set end [expr {$times * $p + 0.2}]
    lappend keys $end 0.0
    olga::pulse neck_yaw $keys
    set br [expr {min(0.2, $end / 3.0)}]  ;# the brows' rise, shorter for a quick shake
    olga::pulse eyebrow_shape [list $br -25 [expr {$end - 0.5 * $br}] -25 $end 0.0] \
        -scale [expr {[dict get $ef amplitude] / 1.0}]
    return $end
}
olga::doc olga::shake "?-times n? ?-amplitude deg? ?-duration s? ?-effort e?" {
Shake the head "no" `-times` times (default 2): `neck_yaw` swings `-amplitude` degrees
(default 12) to each side, each swing 75 % of the one before, `-duration` seconds a swing
pair; the brows frown a little meanwhile.  Additive.
}

proc ::olga::beat args {
    olga::options $args {-effort 0.7 -arm right -duration 0.35}
    set arms [olga::Arms $arm]
    set ef [olga::effort $effort]
    set amp [dict get $ef amplitude]
    set ts [expr {$duration / 0.35 / [dict get $ef speed]}]
    olga::pulse neck_pitch {0.1 -5 0.22 1 0.35 0} -scale $amp -timescale $ts
    olga::pulse eyebrow_raise {0.08 35 0.2 30 0.4 0} -scale $amp -timescale $ts
    foreach side $arms {
        olga::pulse elbow_$side {0.12 14 0.35 0} -scale $amp -timescale $ts
        olga::pulse wrist_${side}_pitch {0.1 12 0.3 0} -scale $amp -timescale $ts
        olga::pulse shoulder_${side}_pitch {0.12 5 0.35 0} -scale $amp -timescale $ts
    }
    return [expr {0.4 * $ts}]
}
olga::doc olga::beat "?-effort e? ?-arm left|right|both|none? ?-duration s?" {
A beat: the emphasis on a stressed word.  A quick small downward head stroke, a flash of the
eyebrows and a short downward flick of the forearm and hand of `-arm` (default right), all
additive, over `-duration` seconds (0.35); effort (default 0.7) makes it sharper and bigger.
Put one on a word with a speech mark: `olga::say "This is <mark name='b'/>very good"
-marks {b beat}`.
}

proc ::olga::listen args {
    olga::options $args {-duration 3.0 -intensity 1.0 -side left -onset 0.6}
    set s [expr {$side eq "right" ? -1.0 : 1.0}]
    set hold [expr {max(0.0, $duration - 2 * $onset)}]
    foreach {name value} [list neck_roll [expr {7.0 * $s}] neck_pitch 3.0 \
                              eyebrow_raise 25 smile 12] {
        olga::stroke $name [expr {$value * $intensity}] -mode add -rise $onset -hold $hold \
            -back $onset
    }
    return [expr {2 * $onset + $hold}]
}
olga::doc olga::listen "?-duration s? ?-intensity f? ?-side left|right? ?-onset s?" {
Attentive listening: the head tilts towards `-side` and comes up a little, the eyebrows rise and
a slight smile appears, for `-duration` seconds (default 3, including the `-onset` of 0.6 s in
and out).  Additive, so it can be combined with `lookat` and with speech.
}

# ---------------------------------------------------------------------------- arms

proc ::olga::HandShape {side rise hold back {index 0} {fingers 85} {thumb 55}} {
    foreach {name value} [list index_${side}_curl $index fingers_${side}_curl $fingers \
                              thumb_${side}_curl $thumb] {
        olga::stroke $name $value -rise $rise -hold $hold -back $back
    }
}

proc ::olga::point {target args} {
    olga::options $args {-arm auto -duration 0.6 -effort 0.5 -hold 1.0 -look 1}
    if {$arm ni {left right auto}} {
        return -code error -errorcode [list OLGA BadArm $arm] \
            "bad arm \"[olga::Shown $arm]\": must be left, right, or auto"
    }
    set ef [olga::effort $effort]
    set rise [expr {max(0.1, $duration / [dict get $ef speed])}]
    set back [expr {1.2 * $duration}]
    set extend [expr {0.95 + 0.04 * min(1.0, max(0.0, $effort))}]
    set total [expr {1.3 * $rise + $hold + $back}]
    if {$look} {
        set glance [lookat $target -duration [expr {0.8 * $rise}] -head 0.35 \
                        -hold [expr {$rise + $hold}]]
        set total [expr {max($total, $glance)}]  ;# a quick point: the glance takes longer
    }
    try {
        set pose [olga::armpose $arm -extend $extend -- $target]
    } trap {OLGA IKError} {msg} {
        # no arm to point with: the head points (the look above, held longer)
        if {!$look} {
            set total [expr {max($total, [lookat $target -duration $rise -head 0.8 -hold $hold])}]
        }
        return $total
    }
    foreach {name value} $pose {
        olga::stroke $name $value -rise $rise -hold $hold -back $back \
            -overshoot [dict get $ef overshoot]
    }
    olga::HandShape [olga::Side $pose] [expr {0.8 * $rise}] [expr {0.5 * $rise + $hold}] $back
    return $total
}
olga::doc olga::point "target ?-arm left|right|auto? ?-duration s? ?-effort e? ?-hold s? ?-look 0|1?" {
Point at a target with the index finger: the arm pose (shoulder, elbow, wrist) is computed by
inverse kinematics (`olga::armpose`) so that the hand tip lies on the line from the shoulder
to the target.  `target`: `left`, `right` (the character's), `up`, `down`, `forward`,
`{azimuth elevation}` (degrees; azimuth positive to the character's left), `{x y z}` (mm), a
named target (`olga::target`) or a landmark.  `-arm auto` (default) takes the arm on the
target's side.  The arm rises in `-duration` seconds (0.6 at effort 0.5), holds `-hold` seconds
(1.0) and comes back down; `-effort` (0..1) makes the rise faster, the arm straighter and adds an
overshoot.  With `-look 1` the eyes and head glance at the target meanwhile.  A character
without arms points with its head.  Returns the length in seconds.

    point right
    point {-30 10} -effort 0.9
    point {300 -100 400} -hold 2
}

proc ::olga::WavePoses {side extend} {
    set s [expr {$side eq "left" ? 1.0 : -1.0}]
    set poses {}
    foreach az {0 -14 14} {
        lappend poses [olga::armpose $side -extend $extend -- [list [expr {$s * (55 + $az)}] 55]]
    }
    return $poses
}

proc ::olga::wave args {
    olga::options $args {-arm right -times 3 -duration 0.5 -effort 0.5 -period 0.32}
    set times [olga::Count -times $times 1 100]
    set ef [olga::effort $effort]
    set rise [expr {$duration / [dict get $ef speed]}]
    set period [expr {$period / sqrt([dict get $ef speed])}]
    try {
        lassign [olga::WavePoses $arm [expr {0.62 - 0.1 * $effort}]] up a b
    } trap {OLGA IKError} {msg} {
        # no arm: a friendly head wobble instead
        olga::pulse neck_roll {0.2 6 0.5 -6 0.8 5 1.1 0} -scale [dict get $ef amplitude]
        return 1.1
    }
    set names [dict keys $up]
    set total [expr {$rise + $times * $period + 1.2 * $duration}]
    foreach name $names {
        set was [olga::held $name]
        set keys [list $rise [dict get $up $name]]
        set t $rise
        for {set i 0} {$i < $times} {incr i} {
            lappend keys [expr {$t + 0.5 * $period}] [dict get $a $name]
            lappend keys [expr {$t + $period}] [dict get $b $name]
            set t [expr {$t + $period}]
        }
        lappend keys [expr {$t + min(0.15, 0.5 * ($total - $t))}] [dict get $up $name] $total $was
        olga::traj $name $keys -interp smooth -layer gesture
    }
    olga::HandShape $arm [expr {0.8 * $rise}] [expr {$total - 0.8 * $rise - $duration}] \
        $duration 0 0 10
    olga::pulse neck_roll [list $rise [expr {$arm eq "left" ? 4 : -4}] \
        [expr {$total - $duration}] [expr {$arm eq "left" ? 4 : -4}] $total 0]
    return $total
}
olga::doc olga::wave "?-arm left|right? ?-times n? ?-duration s? ?-effort e? ?-period s?" {
Wave hello: the hand rises beside the head (arm pose by inverse kinematics), swings
`-times` times (default 3) from side to side, `-period` seconds (0.32) a swing, and comes
back down; the head tilts a little towards it.  Higher `-effort` raises it faster, swings
quicker and wider.  A character without arms wobbles its head.  Returns the length.
}

proc ::olga::shrug args {
    olga::options $args {-duration 1.2 -intensity 1.0 -effort 0.5}
    set ef [olga::effort $effort]
    set k [expr {$intensity * [dict get $ef amplitude]}]
    set rise [expr {0.3 / [dict get $ef speed]}]
    set hold [expr {max(0.0, $duration - 2 * $rise - 0.3)}]
    set back [expr {$rise + 0.3}]
    foreach side {left right} {
        foreach {name value} [list shoulder_${side}_roll 14 elbow_$side 70 \
                                  shoulder_${side}_yaw -25 wrist_${side}_pitch -35 \
                                  shoulder_${side}_pitch 12 \
                                  fingers_${side}_curl 10 index_${side}_curl 5] {
            olga::stroke $name [expr {$value * $k}] -mode add -rise $rise -hold $hold \
                -back $back -overshoot [dict get $ef overshoot]
        }
    }
    foreach {name value} {neck_roll 6 neck_pitch -4 eyebrow_raise 55 eyebrow_shape 30 lip_protrusion 25} {
        olga::stroke $name [expr {$value * $k}] -mode add -rise $rise -hold $hold -back $back
    }
    return [expr {2 * $rise + $hold + 0.3}]
}
olga::doc olga::shrug "?-duration s? ?-intensity f? ?-effort e?" {
Shrug "I don't know": forearms out with the palms up, shoulders and head tilted, brows up and
lips pushed out, for `-duration` seconds (default 1.2).  Additive on the arms, so it starts
from wherever they are.
}

proc ::olga::think args {
    olga::options $args {-duration 3.0 -arm right -side left -onset 0.7}
    set s [expr {$side eq "right" ? -1.0 : 1.0}]
    set hold [expr {max(0.0, $duration - 2 * $onset)}]
    lookat [list [expr {28 * $s}] 18] -duration $onset -head 0.3 -hold $hold
    foreach {name value} {eyebrow_shape -30 eyelid_closure 15 lip_protrusion 20 neck_roll 4} {
        olga::stroke $name [expr {$name eq "neck_roll" ? $value * $s : $value}] -mode add \
            -rise $onset -hold $hold -back $onset
    }
    if {[olga::hasparam elbow_$arm]} {
        try {
            set chin [olga::locate [expr {[olga::landmark? chin] ? "chin" : "nose_tip"}]]
            lassign $chin x y z
            set pose [olga::armpose $arm -extend 1.0 -- [list $x [expr {$y + 6}] [expr {$z + 20}]]]
            foreach {name value} $pose {
                olga::stroke $name $value -rise $onset -hold $hold -back $onset
            }
            olga::HandShape $arm $onset $hold $onset 20 75 60
        } trap {OLGA IKError} {msg} {}
    }
    return [expr {2 * $onset + $hold}]
}
olga::doc olga::think "?-duration s? ?-arm left|right|none? ?-side left|right? ?-onset s?" {
Thinking: the gaze goes up and away to `-side`, the head follows a little, the brows knit, the
lips purse and the hand of `-arm` comes up to the chin (arm pose by inverse kinematics), for
`-duration` seconds (default 3, with `-onset` 0.7 s in and out).
}

proc ::olga::landmark? {name} {
    # 1 if the character has a landmark called name.
    expr {[catch {olga::locate $name}] == 0}
}

# ---------------------------------------------------------------------------- global names

::olga::Publish {point wave nod shake shrug beat think listen lookat blink}
