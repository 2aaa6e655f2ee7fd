# Tcl package index of the toolkit's Tcl side: `package require olga`.
package ifneeded olga 0.1 [list source [file join $dir olga.tcl]]
