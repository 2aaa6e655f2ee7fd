# showcase.tcl -- a short tour of the gesture and expression templates (about 20 s).
#
#     olga run tcl/examples/showcase.tcl                   the window (or headless, real time)
#     olga render tcl/examples/showcase.tcl -o showcase.mp4 --width 640 --height 480 --fps 25
#
# Gestures in the speech start on their word (SSML marks, olga::say -marks); the rest is
# scheduled on the animation clock when the speech has ended (-command, olga::sequence), so the
# same script plays in real time in the window and frame by frame into a video.

olga::idle on -seed 7                ;# blinks, breathing, small head and eye movements
olga::camera preset body
olga::camera zoom 1.35
olga::camera pan 0 0.12
olga::target oven {-420 -120 420}    ;# a point in the scene, to Olga's right (mm)

proc ::Tour {} {
    olga::sequence {
        0.3 {neutral; think -duration 2.6}
        3.3 {surprise -duration 1.2; nod -times 2}
        4.9 {shake -times 2; frown -duration 1.4}
        6.6 {shrug}
        8.1 {sad -duration 1.6}
        10.0 {listen -duration 2.2; lookat {20 5} -hold 1.4}
        12.5 {lookat camera; smile -intensity 0.8 -duration 1.5; nod -times 1; blink}
    }
}

lookat camera
smile -intensity 0.6
olga::say "Hello! <mark name='hi'/>I am Olga. Look at <mark name='oven'/>this oven: it is <mark name='fast'/>really fast!" \
    -marks {
        hi {wave -times 3}
        oven {point oven -hold 1.4 -effort 0.7}
        fast {beat -arm left -effort 0.9}
    } -command ::Tour
