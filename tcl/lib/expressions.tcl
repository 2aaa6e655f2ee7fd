# expressions.tcl -- facial expressions: smile, surprise, frown, sad, neutral, and
# olga::expression to define more.
#
# An expression is a set of additive offsets {param value ...} at intensity 1, played on layer
# `expression` (priority 20): it adds to what speech and gestures do, so a smile widens the mouth
# while speaking and a sad face looks down while nodding, and the speech layer still closes the
# lips for /p/.  A new expression replaces the one before (its offsets go to 0 where the new
# one has none), smoothly.  Parameters a character lacks are skipped.

namespace eval ::olga {
    variable Expressions [dict create \
        smile    {smile 95 mouth_width 40 eyelid_closure 12 eyebrow_raise 12} \
        surprise {eyebrow_raise 95 eyebrow_shape 20 jaw_rotation 9 lip_rounding 30 neck_pitch 3} \
        frown    {eyebrow_shape -100 eyebrow_raise -45 eyelid_closure 22 lip_protrusion 30 neck_pitch -4} \
        sad      {eyebrow_shape 90 eyebrow_raise 10 eyelid_closure 30 lip_protrusion 15 neck_pitch -7 gaze_pitch -8} \
        neutral  {}]
}

proc ::olga::Express {name arglist} {
    variable Expressions
    olga::options $arglist {-intensity 1.0 -duration 0 -onset 0.3}
    if {![string is double -strict $intensity] || $intensity < 0} {
        return -code error -errorcode [list OLGA BadIntensity $intensity] \
            "expected an intensity >= 0 but got \"$intensity\""
    }
    set offsets [dict get $Expressions $name]
    set onset [expr {max(0.02, double($onset))}]
    set duration [expr {double($duration)}]
    set params {}
    dict for {n offsets_} $Expressions {
        foreach {p v} $offsets_ {
            if {$p ni $params} {
                lappend params $p
            }
        }
    }
    foreach p $params {
        set v [expr {[dict exists $offsets $p] ? [dict get $offsets $p] * $intensity : 0.0}]
        set keys [list $onset $v]
        if {$duration > 0} {
            set hold [expr {max($onset, $duration - $onset)}]
            lappend keys $hold $v [expr {$hold + $onset}] 0.0
        }
        olga::move $p $keys -mode add -layer expression -interp smooth
    }
    if {$duration > 0} {
        return [expr {max($onset, $duration - $onset) + $onset}]
    }
    return $onset
}

proc ::olga::expression {name {offsets ""}} {
    # Define (or, with no offsets, show) an expression, and make its procedure.
    variable Expressions
    if {[llength [info level 0]] == 2} {
        if {![dict exists $Expressions $name]} {
            return -code error -errorcode [list OLGA NoExpression $name] \
                "no expression \"$name\": must be [::olga::Either [dict keys $Expressions]]"
        }
        return [dict get $Expressions $name]
    }
    if {[llength $offsets] % 2} {
        return -code error -errorcode {OLGA BadExpression} \
            "an expression is a list of parameter-offset pairs, got [llength $offsets] words"
    }
    dict set Expressions $name $offsets
    proc ::olga::$name args "::olga::Express [list $name] \$args"
    namespace eval ::olga [list namespace export $name]
    ::olga::Publish [list $name]
    return $name
}
olga::doc olga::expression "name ?offsets?" {
Define a facial expression `name` as additive offsets `{param value ...}` at intensity 1 and
make a command `name ?-intensity f? ?-duration s? ?-onset s?` that shows it (also in the
global namespace if the name is free).  With only a name, return its offsets.

    olga::expression wink_smile {smile 50 eyelid_closure_left 90 eyebrow_raise 20}
    wink_smile -intensity 0.8 -duration 1.5
}

foreach ::olga::Name {smile surprise frown sad neutral} {
    proc ::olga::$::olga::Name args "::olga::Express $::olga::Name \$args"
    namespace eval ::olga [list namespace export $::olga::Name]
}
unset ::olga::Name
::olga::Publish {smile surprise frown sad neutral}

set ::olga::Usage "?-intensity f? ?-duration s? ?-onset s?"
olga::doc olga::smile $::olga::Usage {
Smile: mouth corners up and out, a slight squint, brows a little up.  `-intensity` scales it
(default 1), `-onset` is the time to appear (0.3 s), `-duration` how long it shows in total
before fading back (default 0: it stays until another expression or `neutral`).  Additive on
layer `expression`: it combines with speech.
}
olga::doc olga::surprise $::olga::Usage {
Surprise: brows high, jaw dropped, lips rounded, head up a little.  Options as for `smile`.
}
olga::doc olga::frown $::olga::Usage {
Frown: brows down and together, eyes narrowed, lips pushed out, head down a little.  Options as
for `smile`.
}
olga::doc olga::sad $::olga::Usage {
Sad: inner ends of the brows raised, heavy lids, head and eyes down.  Options as for `smile`.
}
olga::doc olga::neutral $::olga::Usage {
Back to the neutral face: every expression offset goes to 0 in `-onset` seconds.
}
unset ::olga::Usage
