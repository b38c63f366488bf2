// Failure mission: a syntax error in a .rhai mission (line 4).
let m = mission("syntax_error");
m.robot("../../missions/robots/paper_snake15.yaml");
m.phase(#{ name: "start", controller: "hold" ];
