"""The operator window: Qt widgets that draw StepResults and forward operator intent.

The window never runs SLAM itself: a `SlamWorker` on its own QThread owns the
source and the pipeline state, and the widgets here only draw the latest
`FrameUpdate` and send commands and parameters back by queued signals.
"""
