# Compositor settings of the honey preset, loaded over config/compositor.yaml when fluid:=honey
# (pipeline.launch, fiv_batch --fluid honey). Beer-Lambert absorption per RGB channel: honey
# passes red, absorbs blue most (amber; a 16 cm pool seen through ~0.35 m of it: about 87 / 50 / 4 %).
absorption: [0.4, 2.0, 9.0]   # [1/m]
