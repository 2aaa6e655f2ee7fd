"""The microwave-oven demo: Olga as a spoken dialogue system for consumer information, as in
the paper's application (spoken and typed questions, a 2D panel of ovens, gaze and pointing at
what she talks about, direct manipulation).

- :mod:`.ovens`: the domain (the ovens and their figures);
- :mod:`.dialogue`: understanding a question (intent and slots), the dialogue state (frames,
  history, "it" / "this one"), answers as text with marks;
- :mod:`.asr`: PocketSphinx 5 with a JSGF grammar built from the domain;
- :mod:`.layout`: where the ovens are on screen and in Olga's space (gaze and pointing
  targets), and the rays' hits for the tests;
- :mod:`.app`: the Tk window, the states (listening, thinking, speaking), ``--remote``.

It drives Olga only through public Tcl commands (:class:`.app.Stage`), locally or through
``olga.client`` against ``olga serve``.
"""
