# alight: the two commands a new user needs are `make run` and `make test`.
PRESET ?= release
BUILD_DIR := build/$(PRESET)
ALIGHT := $(BUILD_DIR)/apps/alight/alight
JOBS ?= $(shell nproc)

.PHONY: all deps configure build run test bench eval-photos fuzz fuzz-build fuzz-smoke format clean

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	@cmake --preset $(PRESET) > /dev/null

build: configure
	@cmake --build --preset $(PRESET) -j $(JOBS)

run: build
	$(ALIGHT) land

# The fuzz smoke run goes first so that CTest's summary is the last thing printed.
test: build
	@$(MAKE) --no-print-directory fuzz-smoke
	ctest --preset $(PRESET) -j $(JOBS)

# libFuzzer targets (fuzz/): a separate clang build; `make fuzz FUZZ_SECONDS=600` to fuzz longer.
FUZZ_DIR := build/fuzz
FUZZ_SECONDS ?= 60
FUZZ_SMOKE_SECONDS ?= 5

fuzz-build: deps
	@cmake -S . -B $(FUZZ_DIR) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_COMPILER=clang++ -DALIGHT_FUZZ=ON -DALIGHT_BUILD_TESTS=OFF > /dev/null
	@cmake --build $(FUZZ_DIR) --target alight_fuzzers -j $(JOBS)

fuzz: fuzz-build
	@bash fuzz/run.sh $(FUZZ_DIR) $(FUZZ_SECONDS)

fuzz-smoke:
	@if command -v clang++ > /dev/null; then \
	  $(MAKE) --no-print-directory fuzz-build && bash fuzz/run.sh $(FUZZ_DIR) $(FUZZ_SMOKE_SECONDS); \
	else echo "fuzz-smoke: clang++ not found, skipped"; fi

bench: build
	$(ALIGHT) bench detect

# The bare ellipse detector beside OpenCV's EdgeDrawing on labelled photographs: the pictures of
# Debian's opencv-doc (installed; labels in data/photos/opencv_samples.yaml), then the held-out
# pictures of python3-skimage (unpacked into build/photos, not installed; skimage_samples.yaml).
eval-photos: build
	@bash scripts/install-deps.sh opencv-doc
	@bash scripts/fetch-skimage-photos.sh build/photos
	$(ALIGHT) eval ellipses
	$(ALIGHT) eval ellipses --truth data/photos/skimage_samples.yaml

format:
	@find include src apps bench -name '*.h' -o -name '*.cpp' | xargs clang-format -i

clean:
	rm -rf build
