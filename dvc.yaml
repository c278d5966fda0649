# The pipeline: one sweep stage per figure (its points run in parallel inside the stage, and a point
# whose parameters and algorithm code are unchanged is reused from its persisted directory: DVC has
# no parallel stages, and a stage per point would run them one at a time), one papermill stage per
# figure, and the report. `dvc repro` (via `make reproduce`) builds everything.
vars:
  - params/pipeline.yaml

stages:
  sweep_fig2:
    cmd: python -m irs_lib sweep params/fig2.yaml --base params/${profile}.yaml --out results/fig2 --summary results/fig2.csv
    deps:
      - irs_lib
      - params/paper.yaml
      - params/smoke.yaml
      - params/fig2.yaml
    params:
      - params/pipeline.yaml:
          - profile
    outs:
      - results/fig2:
          persist: true
          cache: false
      - results/fig2.csv

  sweep_fig3:
    cmd: python -m irs_lib sweep params/fig3.yaml --base params/${profile}.yaml --out results/fig3 --summary results/fig3.csv --no-rrd
    deps:
      - irs_lib
      - params/paper.yaml
      - params/smoke.yaml
      - params/fig3.yaml
    params:
      - params/pipeline.yaml:
          - profile
    outs:
      - results/fig3:
          persist: true
          cache: false
      - results/fig3.csv

  sweep_fig4:
    cmd: python -m irs_lib sweep params/fig4.yaml --base params/${profile}.yaml --out results/fig4 --summary results/fig4.csv --no-rrd
    deps:
      - irs_lib
      - params/paper.yaml
      - params/smoke.yaml
      - params/fig4.yaml
    params:
      - params/pipeline.yaml:
          - profile
    outs:
      - results/fig4:
          persist: true
          cache: false
      - results/fig4.csv

  sweep_robustness:
    cmd: python -m irs_lib sweep params/robustness.yaml --base params/${profile}.yaml --out results/robustness --summary results/robustness.csv --min-distance-csv results/robustness_min_distance.csv
    deps:
      - irs_lib
      - params/paper.yaml
      - params/smoke.yaml
      - params/robustness.yaml
    params:
      - params/pipeline.yaml:
          - profile
    outs:
      - results/robustness:
          persist: true
          cache: false
      - results/robustness.csv
      - results/robustness_min_distance.csv

  fig2_trajectories:
    cmd: >-
      mkdir -p reports/notebooks reports/figures &&
      papermill --cwd . -k irs-lib --no-progress-bar notebooks/fig2_trajectories.ipynb reports/notebooks/fig2_trajectories.ipynb
      -p results_dir results/fig2 -p summary_csv results/fig2.csv -p figures_dir reports/figures
    deps:
      - notebooks/fig2_trajectories.ipynb
      - irs_lib/pipeline/plotting.py
      - results/fig2.csv
      - results/fig2
    outs:
      - reports/notebooks/fig2_trajectories.ipynb:
          cache: false
      - reports/figures/fig2_trajectories.png
      - reports/figures/fig2_trajectories.pdf

  fig3_rate_vs_pm:
    cmd: >-
      mkdir -p reports/notebooks reports/figures &&
      papermill --cwd . -k irs-lib --no-progress-bar notebooks/fig3_rate_vs_pm.ipynb reports/notebooks/fig3_rate_vs_pm.ipynb
      -p summary_csv results/fig3.csv -p figures_dir reports/figures
    deps:
      - notebooks/fig3_rate_vs_pm.ipynb
      - irs_lib/pipeline/plotting.py
      - results/fig3.csv
    outs:
      - reports/notebooks/fig3_rate_vs_pm.ipynb:
          cache: false
      - reports/figures/fig3_rate_vs_pm.png
      - reports/figures/fig3_rate_vs_pm.pdf

  fig4_rate_vs_L:
    cmd: >-
      mkdir -p reports/notebooks reports/figures &&
      papermill --cwd . -k irs-lib --no-progress-bar notebooks/fig4_rate_vs_L.ipynb reports/notebooks/fig4_rate_vs_L.ipynb
      -p summary_csv results/fig4.csv -p figures_dir reports/figures
    deps:
      - notebooks/fig4_rate_vs_L.ipynb
      - irs_lib/pipeline/plotting.py
      - results/fig4.csv
    outs:
      - reports/notebooks/fig4_rate_vs_L.ipynb:
          cache: false
      - reports/figures/fig4_rate_vs_L.png
      - reports/figures/fig4_rate_vs_L.pdf

  convergence:
    cmd: >-
      mkdir -p reports/notebooks reports/figures &&
      papermill --cwd . -k irs-lib --no-progress-bar notebooks/convergence.ipynb reports/notebooks/convergence.ipynb
      -p results_dir results/fig2 -p summary_csv results/fig2.csv -p figures_dir reports/figures
    deps:
      - notebooks/convergence.ipynb
      - irs_lib/pipeline/plotting.py
      - results/fig2.csv
      - results/fig2
    outs:
      - reports/notebooks/convergence.ipynb:
          cache: false
      - reports/figures/convergence.png
      - reports/figures/convergence.pdf

  robustness:
    cmd: >-
      mkdir -p reports/notebooks reports/figures &&
      papermill --cwd . -k irs-lib --no-progress-bar notebooks/robustness.ipynb reports/notebooks/robustness.ipynb
      -p summary_csv results/robustness.csv -p min_distance_csv results/robustness_min_distance.csv -p figures_dir reports/figures
    deps:
      - notebooks/robustness.ipynb
      - irs_lib/pipeline/plotting.py
      - results/robustness.csv
      - results/robustness_min_distance.csv
    outs:
      - reports/notebooks/robustness.ipynb:
          cache: false
      - reports/figures/robustness.png
      - reports/figures/robustness.pdf

  report:
    cmd: python -m irs_lib report --results results --figures reports/figures --out reports/report.html
    deps:
      - irs_lib/pipeline/report.py
      - irs_lib/pipeline/claims.py
      - params
      - results/fig2.csv
      - results/fig3.csv
      - results/fig4.csv
      - results/robustness.csv
      - results/robustness_min_distance.csv
      - reports/figures/fig2_trajectories.png
      - reports/figures/fig3_rate_vs_pm.png
      - reports/figures/fig4_rate_vs_L.png
      - reports/figures/convergence.png
      - reports/figures/robustness.png
    outs:
      - reports/report.html:
          cache: false
