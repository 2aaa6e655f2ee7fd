# idle.tcl -- idle life is on by default (blinks, small head and eye movements, breathing).
# Switch it off with `olga::idle off`.  An interpreter without a session (the one that only
# documents the commands) has nothing to animate.
if {[catch {olga::idle on}]} {
    # no session on stage: nothing to do
}
