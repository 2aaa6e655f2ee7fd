# olga.tcl -- the Tcl side of the toolkit: package `olga`.
#
# Loaded at start into every interpreter (`package require olga`).  The commands written in
# Python (olga::param, olga::traj, ...) are already there; this file adds helper procedures
# written in Tcl, documented with `olga::doc` so that `olga::help` shows them, and then sources
# the template files of tcl/lib/*.tcl (gestures, expressions) in name order.
#
# Conventions: user commands are lowercase, internal procs are CamelCase; times in seconds,
# angles in degrees, other values in each parameter's unit.

package require Tcl 8.6
package provide olga 0.1

namespace eval ::olga {
    # In a client's safe interpreter (olga serve) there is no `file`: the server reads this
    # file and tcl/lib/*.tcl and evaluates them there itself.
    variable dir [expr {[info commands ::file] eq "" ? ""
                        : [file dirname [file normalize [info script]]]}]
}

# ---------------------------------------------------------------------------- options

proc ::olga::options {arglist defaults} {
    # Parse `-option value` pairs of a template procedure's `args` into variables of the
    # caller, with defaults: `olga::options $args {-intensity 1.0 -duration 0.5}` sets
    # `intensity` and `duration`.  An unknown option is an error in Tcl's words.
    set names [dict keys $defaults]
    foreach name $names {
        uplevel 1 [list set [string range $name 1 end] [dict get $defaults $name]]
    }
    if {[llength $arglist] % 2} {
        set usage [lmap n $names {format "?%s value?" $n}]
        set caller [lindex [info level -1] 0]
        return -code error -errorcode {TCL WRONGARGS} \
            "wrong # args: should be \"$caller [join $usage]\""
    }
    foreach {name value} $arglist {
        set matches [lsearch -all -inline -glob $names "$name*"]
        if {$name in $names} {
            set matches [list $name]
        }
        if {[llength $matches] != 1} {
            return -code error -errorcode [list TCL LOOKUP INDEX option $name] \
                "bad option \"$name\": must be [::olga::Either $names]"
        }
        set option [lindex $matches 0]
        if {[::olga::IsNumber [dict get $defaults $option]] && ![::olga::IsNumber $value]} {
            # an option whose default is a number takes a finite number of sensible size
            return -code error -errorcode [list TCL VALUE NUMBER $option] \
                "expected a finite number for $option but got \"[::olga::Shown $value]\""
        }
        if {$option in {-duration -onset -period -rise -back}} {
            set value [::olga::Seconds $option $value [expr {[dict get $defaults $option] > 0}]]
        }
        uplevel 1 [list set [string range $option 1 end] $value]
    }
}

proc ::olga::Seconds {option value positive} {
    # A time option (-duration, -onset, ...): seconds up to an hour, more than 0 where the
    # default is (a gesture of no length has no shape), else at least 0.
    if {($positive ? $value > 0 : $value >= 0) && $value <= 3600} {
        return $value
    }
    set least [expr {$positive ? "more than 0" : "at least 0"}]
    return -code error -errorcode [list TCL VALUE NUMBER $option] \
        "expected seconds, $least and at most 3600, for $option but got \"[::olga::Shown $value]\""
}

proc ::olga::IsNumber {value} {
    # 1 if value is a finite number of magnitude at most 1e12 (what olga commands take).
    if {![string is double -strict $value]} {
        return 0
    }
    if {[catch {expr {abs(double($value))}} m] || $m ne $m || $m > 1e12} {
        return 0
    }
    return 1
}

proc ::olga::Shown {value} {
    # A value as quoted in an error message: long ones cut.
    if {[string length $value] > 60} {
        return "[string range $value 0 56]..."
    }
    return $value
}

proc ::olga::Count {option value {min 0} {max 100}} {
    # An integer min..max for a repeat count such as -times; an error in Tcl's words otherwise.
    if {![string is integer -strict $value] || [catch {expr {int($value)}} n]
            || $n < $min || $n > $max} {
        return -code error -errorcode [list TCL VALUE NUMBER $option] \
            "expected an integer $min..$max for $option but got \"[::olga::Shown $value]\""
    }
    return $n
}
olga::doc olga::options "arglist defaults" {
Parse the `-option value` arguments of a procedure into variables of the caller.

`defaults` is a dict `-name default ...`: every name becomes a variable (without the dash),
set to its default or to the value given in `arglist`.  Unique prefixes are accepted; an
unknown option raises `bad option "-x": must be -a, -b, or -c`.  Template procedures use it:

    proc smile args {
        olga::options $args {-intensity 1.0 -duration 0.5}
        olga::traj mouth_width [list $duration [expr {30 * $intensity}]] -mode add -layer expression
    }
}

proc ::olga::Either {words} {
    if {[llength $words] <= 1} {
        return [lindex $words 0]
    }
    if {[llength $words] == 2} {
        return "[lindex $words 0] or [lindex $words 1]"
    }
    return "[join [lrange $words 0 end-1] {, }], or [lindex $words end]"
}

# ---------------------------------------------------------------------------- parameters

proc ::olga::showparams {{pattern *}} {
    # Print the parameters matching a glob pattern as a table: name, group, value, range, unit.
    set rows {}
    foreach p [olga::params] {
        if {[string match $pattern [dict get $p name]]} {
            lappend rows $p
        }
    }
    if {![llength $rows]} {
        puts "no parameter matches \"$pattern\""
        return
    }
    set w [tcl::mathfunc::max {*}[lmap p $rows {string length [dict get $p name]}]]
    foreach p $rows {
        puts [format "%-*s  %-6s  %8.2f  \[%g, %g\] %s" $w [dict get $p name] \
            [dict get $p group] [dict get $p value] [dict get $p min] [dict get $p max] \
            [dict get $p unit]]
    }
}
olga::doc olga::showparams "?pattern?" {
Print the parameters whose names match a glob `pattern` (default `*`) as a table:
name, group, current value, range and unit.
}

proc ::olga::range {name} {
    # The range {min max} of a parameter.
    foreach p [olga::params] {
        if {[dict get $p name] eq $name} {
            return [list [dict get $p min] [dict get $p max]]
        }
    }
    return -code error -errorcode [list OLGA ParameterError] "no parameter \"$name\""
}
olga::doc olga::range "name" {
The range `{min max}` of a parameter, in its unit.
}

proc ::olga::moveto {name value args} {
    # Move a parameter smoothly to a value over some seconds.
    olga::options $args {-duration 0.3 -interp smooth -layer gesture}
    lassign [olga::range $name] lo hi
    if {![::olga::IsNumber $value] || $value < $lo || $value > $hi} {
        return -code error -errorcode [list OLGA ParameterError $name] \
            "parameter $name: \"[::olga::Shown $value]\" is outside its range \[$lo, $hi\]"
    }
    olga::traj $name [list $duration $value] -interp $interp -layer $layer
}
olga::doc olga::moveto "name value ?-duration seconds? ?-interp linear|smooth|step? ?-layer L?" {
Move a parameter from where it is to `value` over `-duration` seconds (default 0.3),
eased in and out; it stays there.  `value` must lie in the parameter's range, as for
`olga::param` (`olga::traj` clamps instead).  A shorthand for `olga::traj name [list $duration $value]`.
}

proc ::olga::sequence {steps} {
    # Schedule scripts at times from now: {t0 script0 t1 script1 ...}.
    set ids {}
    foreach {t script} $steps {
        lappend ids [olga::at $t $script]
    }
    return $ids
}
olga::doc olga::sequence "steps" {
Schedule several scripts on the animation clock: `steps` is `{t0 script0 t1 script1 ...}`,
times in seconds from now.  Returns the ids (for `olga::at -cancel`).

    olga::sequence {0 {olga::moveto jaw_rotation 12} 0.5 {olga::moveto jaw_rotation 0}}
}

# ---------------------------------------------------------------------------- templates

proc ::olga::SourceLib {} {
    variable dir
    if {$dir eq ""} {
        return
    }
    foreach file [lsort [glob -nocomplain -directory [file join $dir lib] *.tcl]] {
        uplevel #0 [list source $file]
    }
}
::olga::SourceLib
