"""MuJoCo model of the omnidirectional snake: parameters, builder, scene, coupled drive, export, poses.

Entry points: :class:`snake.model.params.ModelParams`, :func:`snake.model.builder.build_model`,
:func:`snake.tools.export.export_models`. See ``docs/model.md``.
"""
