"""The exoskeleton's wing of the optimiser (Carmichael & Liu): it imports the core and the search
wing, never the cable wing.

The problem and its default settings (`problem`), its part of the schema (`schema`), the ROM
model with the user's constraints (`model`), the large sample sets (`sample_sets`) and the
selection stage (`select`), IPOPT refinement (`ipopt`, `refine`, `refine_hard`,
`refine_stages`) and the ε-constraint polish of ROM-ε fronts (`front`).
"""
