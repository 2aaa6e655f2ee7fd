# client.tcl -- drive a running `olga serve` from plain Tcl (tclsh 8.6, no packages).
#
#     tclsh tcl/examples/client.tcl ?port? ?script?
#
# Reads the token from the runtime folder, sends it, then one request, and prints the reply
# line (JSON) and the events that follow for two seconds.

set port [expr {$argc > 0 ? [lindex $argv 0] : 7474}]
set script [expr {$argc > 1 ? [lindex $argv 1] : {olga::say {Hello from Tcl.}; nod}}]

proc runtime_dir {} {
    if {[info exists ::env(XDG_RUNTIME_DIR)] && [file isdirectory $::env(XDG_RUNTIME_DIR)]} {
        set d [file join $::env(XDG_RUNTIME_DIR) olga]
        if {[file isdirectory $d]} {return $d}
    }
    return [file join /tmp olga-[exec id -u]]
}

proc json_string {s} {
    # a Tcl string as a JSON string
    set map [list \\ \\\\ \" \\\" \n \\n \r \\r \t \\t]
    return "\"[string map $map $s]\""
}

set f [open [file join [runtime_dir] server-$port.token]]
set token [string trim [read $f]]
close $f

set sock [socket 127.0.0.1 $port]
fconfigure $sock -translation lf -encoding utf-8 -buffering line
puts $sock "{\"token\": [json_string $token], \"events\": \"all\"}"
puts "hello: [gets $sock]"
puts $sock "{\"id\": 1, \"tcl\": [json_string $script]}"
puts "reply: [gets $sock]"

# the events (speech_start, mark, phoneme, speech_end ...) for two seconds
fconfigure $sock -blocking 0
set until [expr {[clock milliseconds] + 2000}]
while {[clock milliseconds] < $until} {
    if {[gets $sock line] > 0} {
        puts "event: $line"
    } else {
        after 20
    }
}
close $sock
