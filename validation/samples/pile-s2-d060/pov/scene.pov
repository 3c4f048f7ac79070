#version 3.7;
global_settings { assumed_gamma 1.0 max_trace_level 16 adc_bailout 0.01 }
camera { perspective location <-0.009840852,0.033221498,-0.600000000> right <1.568509424,0.000000000,-0.025725783> up <0.000266277,0.999868169,0.016234975> direction <0.054498359,-0.053966923,3.322782831> }
// the room: sky through a window, walls, ceiling light
sky_sphere { pigment { gradient y color_map { [0 rgb <0.55,0.56,0.60>] [0.5 rgb <0.80,0.86,0.95>] [1 rgb <0.60,0.75,1.0>] } } }
light_source { <-0.7, 1.4, -1.1> rgb <1.0,0.98,0.95>*1.1 }
light_source { <0.9, 0.8, -0.9> rgb <0.85,0.9,1.0>*0.45 shadowless }
plane { z, 1.4 pigment { rgb <0.72,0.76,0.80> } finish { diffuse 0.8 } }
box { <-0.55,-0.10,1.39>, <-0.15,0.45,1.395> pigment { rgb <0.25,0.45,0.75> } }
box { <0.25,-0.05,1.39>, <0.70,0.35,1.395> pigment { rgb <0.35,0.62,0.40> } }
box { <-2,0.9,1.38>, <2,1.1,1.39> pigment { rgb <0.9,0.85,0.45> } }
plane { x, -1.6 pigment { rgb <0.80,0.84,0.78> } }
plane { x, 1.8 pigment { rgb <0.78,0.78,0.84> } }
plane { y, 2.2 pigment { rgb 0.9 } }
box { <-1.0,0.5,-2.5>, <0.2,1.6,-2.45> pigment { rgb 1 } finish { emission 1.4 diffuse 0 } }  // window behind the camera
plane { y, -1.2 pigment { checker rgb <0.45,0.45,0.48> rgb <0.55,0.55,0.58> scale 0.3 } }
#declare T_Berry = texture {
    pigment { bozo turbulence 0.7 color_map { [0.0 rgb <0.50,0.025,0.05>] [0.55 rgb <0.42,0.02,0.045>]
                                            [0.70 rgb <0.24,0.01,0.025>] [1.0 rgb <0.16,0.005,0.02>] } scale 0.0022 }
    finish { ambient 0.02 diffuse 0.75 phong 0.6 phong_size 70 specular 0.25 roughness 0.01 reflection 0.025 } }
cylinder { <0,-0.006000,0>, <0,0.000000,0>, 0.13487 pigment { rgb <0.93,0.93,0.90> } finish { diffuse 0.8 specular 0.2 } }
box { <-0.8,-0.03600,-0.5>, <0.8,-0.00600,0.9> pigment { rgb <0.32,0.34,0.42> } finish { diffuse 0.7 specular 0.1 } }
cone { <0,0.000000,0>, 0.066697, <0,0.046123,0>, 0.0 texture { T_Berry scale 0.5 } }
sphere { 0, 1 texture { T_Berry rotate <237.5712470,274.5068178,109.7100531> } scale <0.0067837,0.0064607,0.0064607> rotate y*83.481 translate <0.0044839,0.0477216,-0.0003496> }
sphere { 0, 1 texture { T_Berry rotate <336.0158035,102.0973823,43.5048182> } scale <0.0067837,0.0064607,0.0064607> rotate y*144.863 translate <0.0164155,0.0393732,-0.0012800> }
sphere { 0, 1 texture { T_Berry rotate <213.7084881,151.3948202,183.9874413> } scale <0.0067837,0.0064607,0.0064607> rotate y*39.262 translate <0.0289771,0.0306497,-0.0022594> }
sphere { 0, 1 texture { T_Berry rotate <329.1210005,190.4177189,80.6238810> } scale <0.0067837,0.0064607,0.0064607> rotate y*170.045 translate <0.0414657,0.0219533,-0.0032332> }
sphere { 0, 1 texture { T_Berry rotate <105.5333601,267.3742104,316.1082527> } scale <0.0067837,0.0064607,0.0064607> rotate y*55.627 translate <0.0529314,0.0140706,-0.0041272> }
sphere { 0, 1 texture { T_Berry rotate <135.5100173,127.9463185,61.4171406> } scale <0.0067837,0.0064607,0.0064607> rotate y*41.586 translate <-0.0092389,0.0443743,-0.0004162> }
sphere { 0, 1 texture { T_Berry rotate <3.2517957,35.2125300,228.3915781> } scale <0.0067837,0.0064607,0.0064607> rotate y*105.163 translate <-0.0218402,0.0357059,-0.0009838> }
sphere { 0, 1 texture { T_Berry rotate <80.0603078,230.6662110,44.9335991> } scale <0.0067837,0.0064607,0.0064607> rotate y*60.676 translate <-0.0343364,0.0270413,-0.0015467> }
sphere { 0, 1 texture { T_Berry rotate <191.8392756,165.2499859,63.7647070> } scale <0.0067837,0.0064607,0.0064607> rotate y*51.629 translate <-0.0457959,0.0190906,-0.0020629> }
sphere { 0, 1 texture { T_Berry rotate <233.1663845,153.1758560,310.7569527> } scale <0.0067837,0.0064607,0.0064607> rotate y*164.517 translate <-0.0582495,0.0103914,-0.0026239> }
sphere { 0, 1 texture { T_Berry rotate <57.3639186,55.0567202,111.0102108> } scale <0.0067837,0.0064607,0.0064607> rotate y*27.382 translate <-0.0103645,0.0305503,-0.0274404> }
sphere { 0, 1 texture { T_Berry rotate <85.6506580,12.0138336,314.2035813> } scale <0.0067837,0.0064607,0.0064607> rotate y*161.359 translate <0.0211319,0.0198571,0.0393876> }
sphere { 0, 1 texture { T_Berry rotate <286.4342446,52.1992125,175.0593778> } scale <0.0067837,0.0064607,0.0064607> rotate y*6.587 translate <0.0428263,0.0183317,-0.0189549> }
sphere { 0, 1 texture { T_Berry rotate <97.8825584,129.2357537,233.5319666> } scale <0.0067837,0.0064607,0.0064607> rotate y*149.201 translate <-0.0203546,0.0340736,0.0130946> }
sphere { 0, 1 texture { T_Berry rotate <223.3243454,272.7881551,218.3236390> } scale <0.0067837,0.0064607,0.0064607> rotate y*34.481 translate <0.0228613,0.0320127,0.0147233> }
sphere { 0, 1 texture { T_Berry rotate <328.6040517,115.9167375,248.7197582> } scale <0.0067837,0.0064607,0.0064607> rotate y*97.955 translate <-0.0541141,0.0090350,-0.0268023> }
sphere { 0, 1 texture { T_Berry rotate <269.6743049,342.1904985,356.2968950> } scale <0.0067837,0.0064607,0.0064607> rotate y*106.844 translate <0.0058841,0.0203451,-0.0435419> }
sphere { 0, 1 texture { T_Berry rotate <36.0391760,226.9434047,182.1589977> } scale <0.0067837,0.0064607,0.0064607> rotate y*53.255 translate <-0.0033248,0.0299981,0.0298094> }
sphere { 0, 1 texture { T_Berry rotate <246.9673309,125.4146269,254.5363937> } scale <0.0067837,0.0064607,0.0064607> rotate y*40.224 translate <-0.0304028,0.0156725,-0.0407586> }
sphere { 0, 1 texture { T_Berry rotate <173.4187861,279.5003509,145.2399957> } scale <0.0067837,0.0064607,0.0064607> rotate y*24.735 translate <0.0135112,0.0284985,0.0293407> }
sphere { 0, 1 texture { T_Berry rotate <162.2501310,7.0307334,224.1662108> } scale <0.0067837,0.0064607,0.0064607> rotate y*158.006 translate <-0.0254066,0.0091555,-0.0545464> }
sphere { 0, 1 texture { T_Berry rotate <16.4483373,276.9513798,117.3748073> } scale <0.0067837,0.0064607,0.0064607> rotate y*39.075 translate <-0.0312725,0.0117644,0.0468521> }
sphere { 0, 1 texture { T_Berry rotate <33.9846111,315.4406664,156.0198573> } scale <0.0067837,0.0064607,0.0064607> rotate y*39.298 translate <-0.0164478,0.0107531,0.0554467> }
sphere { 0, 1 texture { T_Berry rotate <285.0196483,212.6897037,341.9376193> } scale <0.0067837,0.0064607,0.0064607> rotate y*50.365 translate <-0.0084065,0.0101778,-0.0581056> }
sphere { 0, 1 texture { T_Berry rotate <339.5104245,138.3854458,47.3167211> } scale <0.0067837,0.0064607,0.0064607> rotate y*82.575 translate <-0.0009763,0.0384075,0.0177606> }
sphere { 0, 1 texture { T_Berry rotate <198.6234758,233.7981211,354.6522682> } scale <0.0067837,0.0064607,0.0064607> rotate y*19.758 translate <0.0414901,0.0144592,-0.0320618> }
sphere { 0, 1 texture { T_Berry rotate <305.1247932,39.2473151,234.7688752> } scale <0.0067837,0.0064607,0.0064607> rotate y*18.841 translate <0.0109922,0.0158481,0.0493845> }
sphere { 0, 1 texture { T_Berry rotate <174.9321904,118.8949142,273.2159296> } scale <0.0067837,0.0064607,0.0064607> rotate y*77.889 translate <-0.0374982,0.0234612,0.0125347> }
sphere { 0, 1 texture { T_Berry rotate <312.2705668,133.9857231,28.8258470> } scale <0.0067837,0.0064607,0.0064607> rotate y*57.002 translate <0.0449396,0.0140331,0.0285097> }
sphere { 0, 1 texture { T_Berry rotate <199.9232477,304.4140958,181.3337915> } scale <0.0067837,0.0064607,0.0064607> rotate y*107.170 translate <-0.0485756,0.0072330,0.0401583> }
sphere { 0, 1 texture { T_Berry rotate <352.0983242,173.1142788,126.0104971> } scale <0.0067837,0.0064607,0.0064607> rotate y*81.182 translate <-0.0275592,0.0221886,0.0307535> }
sphere { 0, 1 texture { T_Berry rotate <207.5130559,79.0916260,208.3263675> } scale <0.0067837,0.0064607,0.0064607> rotate y*87.295 translate <0.0244898,0.0120926,0.0502300> }
sphere { 0, 1 texture { T_Berry rotate <339.8774677,287.0180830,130.2781412> } scale <0.0067837,0.0064607,0.0064607> rotate y*147.284 translate <0.0427134,0.0092214,0.0421362> }
sphere { 0, 1 texture { T_Berry rotate <182.3296435,47.1996365,60.6529965> } scale <0.0067837,0.0064607,0.0064607> rotate y*67.487 translate <0.0213985,0.0200920,-0.0387594> }
sphere { 0, 1 texture { T_Berry rotate <321.4578916,91.5364199,54.2580961> } scale <0.0067837,0.0064607,0.0064607> rotate y*31.965 translate <-0.0199601,0.0185716,0.0420250> }
sphere { 0, 1 texture { T_Berry rotate <339.0883706,310.8560875,93.1460428> } scale <0.0067837,0.0064607,0.0064607> rotate y*94.953 translate <-0.0482836,0.0155962,-0.0162032> }
sphere { 0, 1 texture { T_Berry rotate <340.7011619,34.2070637,347.3356937> } scale <0.0067837,0.0064607,0.0064607> rotate y*50.311 translate <-0.0546989,0.0121405,0.0112445> }
sphere { 0, 1 texture { T_Berry rotate <181.5202463,261.0786663,135.7722412> } scale <0.0067837,0.0064607,0.0064607> rotate y*58.433 translate <0.0409504,0.0215898,0.0105043> }
sphere { 0, 1 texture { T_Berry rotate <33.8251475,340.6786875,296.2728003> } scale <0.0067837,0.0064607,0.0064607> rotate y*139.490 translate <-0.0249555,0.0283639,-0.0205222> }
sphere { 0, 1 texture { T_Berry rotate <210.5603995,83.6395012,39.3016195> } scale <0.0067837,0.0064607,0.0064607> rotate y*70.830 translate <0.0612077,0.0079410,0.0100299> }
sphere { 0, 1 texture { T_Berry rotate <135.1275800,21.5834555,95.9908899> } scale <0.0067837,0.0064607,0.0064607> rotate y*108.924 translate <0.0026386,0.0083667,0.0611852> }
sphere { 0, 1 texture { T_Berry rotate <137.9565189,75.6797009,110.7876915> } scale <0.0067837,0.0064607,0.0064607> rotate y*178.674 translate <0.0580556,0.0075884,-0.0228229> }
sphere { 0, 1 texture { T_Berry rotate <278.8852664,344.0354797,34.0963574> } scale <0.0067837,0.0064607,0.0064607> rotate y*9.118 translate <-0.0476483,0.0126900,0.0274686> }
sphere { 0, 1 texture { T_Berry rotate <341.9291314,312.4899906,133.9771707> } scale <0.0067837,0.0064607,0.0064607> rotate y*35.945 translate <0.0076091,0.0361952,-0.0196159> }
sphere { 0, 1 texture { T_Berry rotate <69.7987718,171.7925702,341.1543025> } scale <0.0067837,0.0064607,0.0064607> rotate y*49.880 translate <-0.0117761,0.0201610,-0.0427045> }
sphere { 0, 1 texture { T_Berry rotate <220.8090980,291.2383086,7.6215513> } scale <0.0067837,0.0064607,0.0064607> rotate y*160.804 translate <0.0059984,0.0069681,-0.0631416> }
sphere { 0, 1 texture { T_Berry rotate <28.0207405,252.5058843,228.2896231> } scale <0.0067837,0.0064607,0.0064607> rotate y*152.216 translate <0.0344327,0.0216590,0.0240646> }
sphere { 0, 1 texture { T_Berry rotate <70.7304208,26.5967920,233.9954043> } scale <0.0067837,0.0064607,0.0064607> rotate y*95.868 translate <0.0395879,0.0093415,-0.0449771> }
sphere { 0, 1 texture { T_Berry rotate <219.3919585,9.4192046,175.3038075> } scale <0.0067837,0.0064607,0.0064607> rotate y*134.401 translate <0.0229413,0.0107744,-0.0531669> }
sphere { 0, 1 texture { T_Berry rotate <128.4442024,168.2060510,115.8540206> } scale <0.0067837,0.0064607,0.0064607> rotate y*96.599 translate <0.0118129,0.0273949,-0.0316148> }
sphere { 0, 1 texture { T_Berry rotate <39.0335767,328.4524136,0.1763754> } scale <0.0067837,0.0064607,0.0064607> rotate y*2.320 translate <-0.0044893,0.0161975,0.0498853> }
sphere { 0, 1 texture { T_Berry rotate <105.7302023,261.2337930,233.7351888> } scale <0.0067837,0.0064607,0.0064607> rotate y*64.427 translate <-0.0392164,0.0066253,-0.0504439> }
sphere { 0, 1 texture { T_Berry rotate <157.3638977,216.4339962,188.4488833> } scale <0.0067837,0.0064607,0.0064607> rotate y*2.389 translate <0.0247540,0.0303460,-0.0160312> }
sphere { 0, 1 texture { T_Berry rotate <188.4370771,308.4175928,289.8128654> } scale <0.0067837,0.0064607,0.0064607> rotate y*47.719 translate <-0.0103647,0.0393213,-0.0130266> }
sphere { 0, 1 texture { T_Berry rotate <126.2716584,112.8594362,203.5076618> } scale <0.0067837,0.0064607,0.0064607> rotate y*2.634 translate <0.0568950,0.0073123,0.0265668> }
sphere { 0, 1 texture { T_Berry rotate <189.0684837,171.7969207,333.1194374> } scale <0.0067837,0.0064607,0.0064607> rotate y*66.622 translate <-0.0412082,0.0145825,-0.0323889> }
sphere { 0, 1 texture { T_Berry rotate <242.4788569,30.3891097,275.5781883> } scale <0.0067837,0.0064607,0.0064607> rotate y*50.026 translate <0.0183346,0.0064672,0.0614260> }
sphere { 0, 1 texture { T_Berry rotate <222.3862249,226.8188081,305.3834488> } scale <0.0067837,0.0064607,0.0064607> rotate y*152.482 translate <0.0516322,0.0064638,-0.0380352> }
sphere { 0, 1 texture { T_Berry rotate <350.3306462,289.4638043,148.1099943> } scale <0.0067837,0.0064607,0.0064607> rotate y*163.794 translate <-0.0487473,0.0068048,-0.0407178> }
sphere { 0, 1 texture { T_Berry rotate <264.1617228,122.2639053,214.7835420> } scale <0.0067837,0.0064607,0.0064607> rotate y*24.788 translate <-0.0223644,0.0233381,-0.0328730> }
sphere { 0, 1 texture { T_Berry rotate <357.7010027,348.3869770,229.2421313> } scale <0.0067837,0.0064607,0.0064607> rotate y*69.273 translate <-0.0369853,0.0232562,-0.0149237> }
sphere { 0, 1 texture { T_Berry rotate <118.8114977,118.3826567,269.9653557> } scale <0.0067837,0.0064607,0.0064607> rotate y*170.659 translate <0.0040486,0.0230288,0.0399944> }
sphere { 0, 1 texture { T_Berry rotate <155.0246755,296.9869830,4.9634543> } scale <0.0067837,0.0064607,0.0064607> rotate y*52.462 translate <0.0309268,0.0227658,-0.0260155> }
sphere { 0, 1 texture { T_Berry rotate <259.7618453,226.5530179,214.6604447> } scale <0.0067837,0.0064607,0.0064607> rotate y*11.998 translate <0.0109695,0.0398449,0.0114300> }
sphere { 0, 1 texture { T_Berry rotate <118.7675841,191.6300012,109.3264780> } scale <0.0067837,0.0064607,0.0064607> rotate y*89.222 translate <0.0634283,0.0064872,-0.0094406> }
sphere { 0, 1 texture { T_Berry rotate <9.5818072,88.9329651,342.7043024> } scale <0.0067837,0.0064607,0.0064607> rotate y*124.845 translate <-0.0592160,0.0068969,0.0230087> }
sphere { 0, 1 texture { T_Berry rotate <145.0395856,108.2183175,133.8345049> } scale <0.0067837,0.0064607,0.0064607> rotate y*36.238 translate <-0.0169061,0.0294491,0.0257015> }
sphere { 0, 1 texture { T_Berry rotate <35.7099967,330.3074442,46.8937745> } scale <0.0067837,0.0064607,0.0064607> rotate y*77.399 translate <-0.0619924,0.0066294,-0.0156043> }
