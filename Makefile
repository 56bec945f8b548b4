# Shortcuts for the scripts the README names (make is optional: the scripts need only bash).
.PHONY: demo test build clean
demo:
	bash scripts/demo.sh
test:
	bash scripts/test.sh
build:
	bash scripts/build.sh
clean:
	rm -rf build
