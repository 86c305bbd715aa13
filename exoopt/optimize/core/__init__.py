"""The optimiser's core, which knows no mechanism and imports nothing from the wings.

The problem base (`problem`), the settings record, each setting declared once (`settings`),
the problem-file schema with the mechanisms' registered parts (`schema`) and problems built in
code (`keywords`), objective expressions (`expression`), the stage protocol (`pipeline`) and
stage results (`stage_result`), the one resumable loop (`resumable`), checkpoints (`checkpoint`,
`codec`) and the stop on signals (`signals`).
"""
