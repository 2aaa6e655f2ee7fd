"""The rows of the editor's command table (``olga::edit::...``), one module per area, each
next to the model part it drives:

=========================  =================================================  ====================
module                     commands                                           model part
=========================  =================================================  ====================
``editor.cmds.files``       open, save, info, undo, redo, history, autosave,   ``editor.files``,
                           quit, character                                    ``editor.history``
``editor.cmds.parameters``  param ..., value, values ...                       ``editor.parameters``
``editor.cmds.deformators`` deformator ..., drive, amount, axis, axes,         ``editor.deformators``,
                           pivot/prototype/target ..., landmark ...           ``editor.landmarks``
``editor.cmds.selection``   select ...                                         ``editor.selection``
``editor.cmds.weights``     weights ..., brush, stroke ..., mirror ...         ``editor.brush``,
                                                                              ``editor.mirror``
``editor.cmds.view``        view ..., part ..., wireframe, overlay,            (the view state of
                           screenshot, bench slider, render                   ``editor.model``)
``editor.cmds.mesh``        part color, part split, faces delete               (``Character.replace``)
``editor.cmds.rig``         rig names, mark, point, clear, auto, list, run     ``olga.rig``
=========================  =================================================  ====================

A new command goes in the module of its area (a new area: a new module, added to
:data:`MODULES`): a function taking the :class:`~editor.commands.EditContext` first, decorated
with that module's ``@command(name, spec)``, calling a method of the editor session
(``ctx.e``).  Each module records its rows in its own ``ROWS`` (``olga.tclbridge.Rows``);
nothing reaches a table until :func:`register` adds them, in the order of :data:`MODULES`
(that order is the order of ``olga::help`` and of the table in docs/editor.md:
``python -m editor.commands`` prints it; ``editor.commands.full_table`` puts them after the
toolkit's).
"""

from __future__ import annotations

import importlib

#: the modules whose rows :func:`register` adds, in this order
MODULES: tuple[str, ...] = ("files", "parameters", "deformators", "selection", "weights", "view",
                            "mesh", "rig")


def register(table) -> None:
    """Add every editor command to ``table``, module by module in the order of :data:`MODULES`."""
    for name in MODULES:
        importlib.import_module(f"editor.cmds.{name}").register(table)
