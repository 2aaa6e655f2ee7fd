"""BML 1.0 (core): parse a block, schedule it against speech, realise it (docs/bml.md).

- :mod:`olga.bml.parse`: hardened XML, the block as data, every check that can be made
  without the stage (elements, attributes, values, references);
- :mod:`olga.bml.lexemes`: each behaviour's timing (its sync points) and the Tcl template that
  realises it;
- :mod:`olga.bml.realizer`: solving the constraints, composition, feedback.
"""

NAMESPACE = "http://www.bml-initiative.org/bml/bml-1.0"
