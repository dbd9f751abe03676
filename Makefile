# FastHand: every target creates the environment it needs first.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
EXPORT_DIR ?= exports
OUT_DIR    ?= out
PROVIDER   ?= cpu
EVAL_DATA  ?= labels:../shared/data/real_val

.PHONY: setup test export demo bench eval synth-sheets clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[train,dev]'
	touch $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

export: $(STAMP)
	$(PY) -m export --out $(EXPORT_DIR)

demo: export
	$(PY) -m runtime.camera --source demo --models $(EXPORT_DIR) --headless \
		--output $(OUT_DIR)/demo.mp4 --json $(OUT_DIR)/demo.jsonl

bench: export
	$(PY) benchmarks/fps.py --provider $(PROVIDER) --models $(EXPORT_DIR)

eval: export
	$(PY) -m training.evaluate --models $(EXPORT_DIR) --data $(EVAL_DATA) --out $(OUT_DIR)/eval --provider $(PROVIDER)

synth-sheets: $(STAMP)
	$(PY) -m training.synth --kind crops --count 36 --seed 0 --out $(OUT_DIR)/synth_crops --sheet $(OUT_DIR)/sheet_crops.png
	$(PY) -m training.synth --kind frames --count 12 --seed 0 --out $(OUT_DIR)/synth_frames --sheet $(OUT_DIR)/sheet_frames.png

clean:
	rm -rf $(EXPORT_DIR) $(OUT_DIR) .pytest_cache
