# The pipeline: one sweep stage per figure (its points run in parallel inside the stage, and a point
# whose parameters, algorithm code and environment are unchanged, and whose files are intact, is
# reused from its persisted directory: DVC has no parallel stages, and a stage per point would run
# them one at a time), one papermill stage per notebook, and the report. `dvc repro` (via
# `make reproduce`) builds everything. Every output is in DVC's cache, so `dvc push` / `dvc pull`
# share the results of a commit (README, "Share results").
# Each stage names the parameters it reads by key, so `dvc params diff` and
# `dvc exp run -S params/fig3.yaml:sweep.jammer_power_dbm=[...]` work. Each stage depends on exactly the
# code it imports, as subpackage directories and top-level modules: a `python -m irs_lib` stage on what
# the command line imports, a notebook stage on what its notebook imports
# (tests/pipeline/test_stage_deps.py derives both from the imports and compares).
# DVC's own views: every sweep's metrics file (`dvc metrics show/diff`, `dvc exp show`) and the rate
# curves of Figs. 3-4 (`plots:` below; `dvc plots show/diff`), README "The pipeline".
vars:
  - params/pipeline.yaml

stages:
  sweep:
    foreach:
      fig2:
        parent: paper
        extra: ""
      fig3:
        parent: paper
        extra: --no-rrd
      fig4:
        parent: paper
        extra: --no-rrd
      robustness:
        parent: paper
        extra: --no-rrd --min-distance-csv results/robustness/min_distance.csv
      # the ablations of the paper's choices: a figure's file with one choice changed (docs/ablations.md)
      ablation_maxmin_pm:
        parent: fig3
        extra: --no-rrd
      ablation_maxmin_L:
        parent: fig4
        extra: --no-rrd
      ablation_non_robust_pm:
        parent: fig3
        extra: --no-rrd
      ablation_cascade:
        parent: fig2
        extra: --no-rrd
      # b-bit IRS phases (not in the paper): the design for the alphabet against the continuous design rounded
      phase_bits:
        parent: paper
        extra: --no-rrd
      # K jammers (not in the paper): the rate with K = 1, 2, 3 jammers transmitting at once
      jammers:
        parent: paper
        extra: --no-rrd
      # the figures on the exact spherical-wave channel (scenario.channel_model: exact, Algorithm 2 warm-started
      # from the far-field design): a figure's file with the channel model changed, compared with it point by point
      exact_fig2:
        parent: fig2
        extra: --no-rrd
      exact_fig3:
        parent: fig3
        extra: --no-rrd
      exact_fig4:
        parent: fig4
        extra: --no-rrd
    do:
      cmd: >-
        python -m irs_lib sweep params/${key}.yaml --base params/${profile}.yaml --out results/${key}
        --summary results/${key}.csv --metrics results/${key}.metrics.json ${item.extra}
      deps:                     # the code `python -m irs_lib` imports (tests/pipeline/test_stage_deps.py)
        - irs_lib/__init__.py
        - irs_lib/__main__.py
        - irs_lib/cli
        - irs_lib/core
        - irs_lib/model
        - irs_lib/solvers
        - irs_lib/config
        - irs_lib/evaluation
        - irs_lib/design
        - irs_lib/io
        - irs_lib/analysis
        - irs_lib/pipeline
      params:
        - params/pipeline.yaml:
            - profile
        - params/${key}.yaml:     # every key of the figure's file (name, sweep, its own overrides, assumptions)
        - params/${item.parent}.yaml:    # every key of the file it extends (an ablation's figure; paper.yaml again for a figure)
        - params/paper.yaml:
            - name
            - scenario
            - radio
            - mobility
            - design
            - evaluation
            - assumptions
        - params/smoke.yaml:
            - scenario
            - mobility
            - design
            - evaluation
            - assumptions
      outs:
        - results/${key}:
            persist: true
        - results/${key}.csv
      metrics:                  # certified rates per point and the claims this sweep decides (dvc metrics show/diff)
        - results/${key}.metrics.json

  # papermill writes each executed notebook once, when it ends or a cell fails (--no-request-save-on-cell-execute:
  # not after every cell as well, 0.3 s of a stage's 5 s)
  notebook:
    foreach:
      # exact: the sweep a figure draws beside its own on the exact channel; a notebook that draws none names
      # its own sweep again (the dependency repeats, which DVC records twice and treats as one)
      fig2_trajectories:
        sweep: fig2
        exact: exact_fig2
        args: -p results_dir results/fig2 -p exact_results_dir results/exact_fig2 -p exact_summary_csv results/exact_fig2.csv
      fig3_rate_vs_pm:
        sweep: fig3
        exact: exact_fig3
        args: -p exact_summary_csv results/exact_fig3.csv
      fig4_rate_vs_L:
        sweep: fig4
        exact: exact_fig4
        args: -p exact_summary_csv results/exact_fig4.csv
      convergence:
        sweep: fig2
        exact: fig2
        args: -p results_dir results/fig2
      robustness:
        sweep: robustness
        exact: robustness
        args: -p min_distance_csv results/robustness/min_distance.csv
      phase_bits:
        sweep: phase_bits
        exact: phase_bits
        args: ""
      jammers:
        sweep: jammers
        exact: jammers
        args: ""
    do:
      cmd: >-
        mkdir -p reports/notebooks reports/figures &&
        papermill --cwd . -k irs-lib --no-progress-bar --no-request-save-on-cell-execute
        notebooks/${key}.ipynb reports/notebooks/${key}.ipynb
        -p summary_csv results/${item.sweep}.csv -p figures_dir reports/figures ${item.args}
      deps:
        - notebooks/${key}.ipynb
        - irs_lib/__init__.py
        - irs_lib/core
        - irs_lib/model
        - irs_lib/solvers
        - irs_lib/config
        - irs_lib/evaluation
        - irs_lib/io
        - irs_lib/analysis
        - irs_lib/figures
        - results/${item.sweep}.csv
        - results/${item.sweep}
        - results/${item.exact}.csv
        - results/${item.exact}
      outs:
        - reports/notebooks/${key}.ipynb
        - reports/figures/${key}.png
        - reports/figures/${key}.pdf
        - reports/figures/${key}.svg

  claims_map:                # every claim over every regime point, under each channel model: the Fig. 3 and Fig. 4 sweeps and their exact ones
    cmd: >-
      mkdir -p reports/notebooks reports/figures &&
      papermill --cwd . -k irs-lib --no-progress-bar --no-request-save-on-cell-execute
      notebooks/claims_map.ipynb reports/notebooks/claims_map.ipynb
      -p results_dir results -p figures_dir reports/figures
    deps:
      - notebooks/claims_map.ipynb
      - irs_lib/__init__.py
      - irs_lib/core
      - irs_lib/model
      - irs_lib/solvers
      - irs_lib/config
      - irs_lib/evaluation
      - irs_lib/io
      - irs_lib/analysis
      - irs_lib/figures
      - results/fig3.csv
      - results/fig3
      - results/fig4.csv
      - results/exact_fig3.csv
      - results/exact_fig3
      - results/exact_fig4.csv
    outs:
      - reports/notebooks/claims_map.ipynb
      - reports/figures/claims_map.png
      - reports/figures/claims_map.pdf
      - reports/figures/claims_map.svg

  channel_models:           # every final design of the figures under the exact spherical-wave channel (no redesign)
    cmd: python -m irs_lib channel-models --results results --sweeps fig2 fig3 fig4 --out results/channel_models.csv
    deps:
      - irs_lib/__init__.py
      - irs_lib/__main__.py
      - irs_lib/cli
      - irs_lib/core
      - irs_lib/model
      - irs_lib/solvers
      - irs_lib/config
      - irs_lib/evaluation
      - irs_lib/io
      - irs_lib/pipeline
      - results/fig2
      - results/fig2.csv
      - results/fig3
      - results/fig3.csv
      - results/fig4
      - results/fig4.csv
    outs:
      - results/channel_models:
          persist: true         # per-point reuse (keyed by each point's own key), like the sweeps
      - results/channel_models.csv

  ablations:                # the ablations against the designs they change: reads the figures' and the ablations' sweeps
    cmd: >-
      mkdir -p reports/notebooks reports/figures &&
      papermill --cwd . -k irs-lib --no-progress-bar --no-request-save-on-cell-execute
      notebooks/ablations.ipynb reports/notebooks/ablations.ipynb
      -p results_dir results -p figures_dir reports/figures
    deps:
      - notebooks/ablations.ipynb
      - irs_lib/__init__.py
      - irs_lib/core
      - irs_lib/model
      - irs_lib/solvers
      - irs_lib/config
      - irs_lib/evaluation
      - irs_lib/io
      - irs_lib/analysis
      - irs_lib/figures
      - results/fig2
      - results/fig2.csv
      - results/fig3.csv
      - results/fig4.csv
      - results/ablation_maxmin_pm.csv
      - results/ablation_maxmin_L.csv
      - results/ablation_non_robust_pm.csv
      - results/ablation_cascade
      - results/ablation_cascade.csv
      - results/channel_models.csv
    outs:
      - reports/notebooks/ablations.ipynb
      - reports/figures/ablations.png
      - reports/figures/ablations.pdf
      - reports/figures/ablations.svg

  report:
    cmd: python -m irs_lib report --results results --figures reports/figures --notebooks reports/notebooks --out reports/report.html
    deps:
      - irs_lib/__init__.py
      - irs_lib/__main__.py
      - irs_lib/cli
      - irs_lib/core
      - irs_lib/model
      - irs_lib/solvers
      - irs_lib/config
      - irs_lib/evaluation
      - irs_lib/io
      - irs_lib/analysis
      - irs_lib/pipeline
      - params
      - environment.lock
      - DEVIATIONS.md
      - results/fig2.csv
      - results/fig3.csv
      - results/fig4.csv
      - results/robustness.csv
      - results/robustness
      - results/phase_bits.csv
      - results/phase_bits
      - results/jammers.csv
      - results/jammers
      # the figures it embeds (SVG)
      - reports/figures/fig2_trajectories.svg
      - reports/figures/fig3_rate_vs_pm.svg
      - reports/figures/fig4_rate_vs_L.svg
      - reports/figures/convergence.svg
      - reports/figures/robustness.svg
      - reports/figures/claims_map.svg
      - reports/figures/ablations.svg
      - reports/figures/phase_bits.svg
      - reports/figures/jammers.svg
      - results/fig3
      - results/fig2
      - results/fig4
      - results/ablation_maxmin_pm.csv
      - results/ablation_maxmin_L.csv
      - results/ablation_non_robust_pm.csv
      - results/ablation_cascade
      - results/ablation_cascade.csv
      - results/channel_models.csv
      # the figures on the exact channel (the section "Do the conclusions survive the exact channel?")
      - results/exact_fig2.csv
      - results/exact_fig2
      - results/exact_fig3.csv
      - results/exact_fig3
      - results/exact_fig4.csv
      - results/exact_fig4
    outs:
      - reports/report.html

# the rate curves of Figs. 3 and 4 (named like their notebooks) for `dvc plots show` / `dvc plots diff REV...`:
# a scatter, since each summary holds every scheme and both D_m (one mark per sweep point); each revision or
# experiment gets its own colour
plots:
  - fig3_rate_vs_pm:
      template: scatter
      x: jammer_power_dbm
      y:
        results/fig3.csv: rate_per_slot_worst_bps_hz
      title: "Fig. 3: per-slot worst-case rate versus p_m (every scheme, D_m = 0 and 20)"
      x_label: jammer power p_m (dBm)
      y_label: per-slot worst-case rate (bit/s/Hz)
  - fig4_rate_vs_L:
      template: scatter
      x: n_elements
      y:
        results/fig4.csv: rate_per_slot_worst_bps_hz
      title: "Fig. 4: per-slot worst-case rate versus L (every scheme, D_m = 0 and 20)"
      x_label: IRS elements L
      y_label: per-slot worst-case rate (bit/s/Hz)
