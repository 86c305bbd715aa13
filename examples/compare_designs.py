"""Compare two 3R designs on one ROM map: Carmichael & Liu's mode 2 designs for ε = 0 and for ε = 0.3.

Both are evaluated with the margin ε = 0.3 on the same samples; the picture shows, per elbow
direction, the share of the human-feasible humeral rotations each reaches (one colour scale),
so it shows where the design chosen for the stricter margin gains. Writes
``compare-designs.png``.
"""

from _common import OUT

from exoopt.exo import Design, RomModel
from exoopt.exo.samples import SampleSet
from exoopt.plotting import plot_rom_maps
from exoopt.published import seed000_cases

cases = {c["eps"]: c for c in seed000_cases() if c["task"] == "full" and c["mode"] == 2}
samples = SampleSet.default()
model = RomModel(samples, mode=2, eps=0.3)
items = []
for eps in (0.0, 0.3):
    design = Design.from_degrees(cases[eps]["design"])
    r = model.evaluate(design)
    print(
        f"Table 3 design for eps {eps:.1f} ({', '.join(f'{v:g}' for v in design.degrees())} deg): "
        f"ROM {r.rom_percent:.2f} % at eps 0.3 (singular {r.n_singular}, colliding {r.n_collision})"
    )
    items.append((f"Table 3, ε {eps:g} design", model.per_sample(design), r))
plot_rom_maps(items, samples, OUT / "compare-designs.png")
print(f"picture: {OUT / 'compare-designs.png'}")
