# Convenience wrappers around run.sh (which does the set-up).
.PHONY: app test setup lint bench
app:
	./run.sh app
test:
	./run.sh test
setup:
	./run.sh setup
lint:
	.venv/bin/ruff format --check vgn app tests bench scenes
	.venv/bin/ruff check vgn app tests bench scenes
	.venv/bin/mypy
bench:
	.venv/bin/python bench/bench_planning.py
	.venv/bin/python bench/bench_train.py
	.venv/bin/python bench/bench_app.py
