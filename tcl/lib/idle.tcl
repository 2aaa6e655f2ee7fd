# idle.tcl -- idle life (blinks, small head and eye movements, breathing) is on by default in
# a live session and off on an offline clock (olga render, video export), where a script says
# `olga::idle on` to have it; see olga::help idle.  An interpreter without a session (the one
# that only documents the commands) has nothing to animate.
if {[catch {olga::idle auto}]} {
    # no session: nothing to animate
}
